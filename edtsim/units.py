"""Unit suffixes of scenario keys and the small parsing helpers every input file shares.

A key ``name_<suffix>`` gives parameter ``name`` (declared in the suffix's SI unit) in another
unit; :data:`SUFFIXES` lists them, :func:`parse_number` reads a YAML number (also ``"1e5"``),
:func:`did_you_mean` suggests the closest known key.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from components.constants import E_CHARGE, K_B, SECONDS_PER_DAY


@dataclass(frozen=True)
class Suffix:
    """A unit suffix: ``key_<suffix>`` onto a parameter declared in ``si_unit``."""

    suffix: str
    si_unit: str
    factor: float
    meaning: str


#: Every accepted suffix (longest match first when parsing).  ``_eV`` appears three times:
#: onto ``J`` (× e), onto ``K`` (temperature, × e/k_B) and onto ``V`` (kT/e, × 1).
SUFFIXES: tuple[Suffix, ...] = (
    Suffix("_km", "m", 1e3, "kilometres"),
    Suffix("_cm", "m", 1e-2, "centimetres"),
    Suffix("_mm", "m", 1e-3, "millimetres"),
    Suffix("_um", "m", 1e-6, "micrometres"),
    Suffix("_m", "m", 1.0, "metres (no conversion)"),
    Suffix("_deg", "rad", math.pi / 180.0, "degrees"),
    Suffix("_rad", "rad", 1.0, "radians (no conversion)"),
    Suffix("_kW", "W", 1e3, "kilowatts"),
    Suffix("_W", "W", 1.0, "watts (no conversion)"),
    Suffix("_kWh", "J", 3.6e6, "kilowatt-hours"),
    Suffix("_Wh", "J", 3600.0, "watt-hours"),
    Suffix("_J", "J", 1.0, "joules (no conversion)"),
    Suffix("_Wh_kg", "J/kg", 3600.0, "watt-hours per kilogram"),
    Suffix("_days", "s", SECONDS_PER_DAY, "days of 86 400 s"),
    Suffix("_h", "s", 3600.0, "hours"),
    Suffix("_min", "s", 60.0, "minutes"),
    Suffix("_s", "s", 1.0, "seconds (no conversion)"),
    Suffix("_g", "kg", 1e-3, "grams"),
    Suffix("_kg", "kg", 1.0, "kilograms (no conversion)"),
    Suffix("_kV", "V", 1e3, "kilovolts"),
    Suffix("_V", "V", 1.0, "volts (no conversion)"),
    Suffix("_mA", "A", 1e-3, "milliamperes"),
    Suffix("_A", "A", 1.0, "amperes (no conversion)"),
    Suffix("_eV", "J", E_CHARGE, "electronvolts (energy)"),
    Suffix("_eV", "K", E_CHARGE / K_B, "electronvolts (temperature kT/e)"),
    Suffix("_eV", "V", 1.0, "electronvolts as kT/e (temperatures declared in V)"),
    Suffix("_K", "K", 1.0, "kelvin (no conversion)"),
    Suffix("_pct", "1", 0.01, "percent"),
)
SUFFIXES_BY_LENGTH = sorted(SUFFIXES, key=lambda s: -len(s.suffix))


def suffixes_for_unit(unit: str) -> list[Suffix]:
    return [s for s in SUFFIXES if s.si_unit == unit]



def did_you_mean(word: Any, candidates: Sequence[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest candidate to ``word`` (difflib, cutoff 0.6), or ``""``."""
    close = difflib.get_close_matches(str(word), list(candidates), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def parse_number(value: Any) -> float | None:
    """A real number from YAML (also ``"1e5"``, which YAML 1.1 reads as a string); an integer
    beyond the float range is ±inf (reported by the range check, never an OverflowError)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        try:
            return float(value)
        except OverflowError:  # beyond ±1.8e308: out of every range
            return math.copysign(math.inf, value)
    if isinstance(value, float):
        return value
    if isinstance(value, str):
        try:
            return float(value.strip())
        except ValueError:
            return None
    return None


def finite_number(value: Any) -> float | None:
    """:func:`parse_number`, but ``None`` also for NaN, ±inf and integers beyond the float range."""
    x = parse_number(value)
    return x if x is not None and math.isfinite(x) else None
