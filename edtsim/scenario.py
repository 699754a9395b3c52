"""Scenarios: YAML → a validated, frozen, hashable :class:`Scenario`.

A scenario file has a few top-level fields and one section per component::

    name: baseline
    start: 1980-04-15T00:00:00Z      # ISO 8601, UTC; any epoch 1900–2030
    duration_days: 1                 # or duration_s / duration_h
    dt_s: 10
    master: gauss-seidel             # or jacobi
    record: true
    orbit:
      initial_altitude_km: 300       # declared parameter "initial_altitude" [m], suffix _km
      initial_inclination_deg: 1
    tether:
      length_km: 20

The keys of a component section are the component's declared parameter names (SI), or a
declared name plus a unit suffix (:data:`SUFFIXES`) that is converted once, here, at the
boundary.  A suffix is accepted only onto a parameter whose declared unit is the suffix's
SI unit (``_deg`` only onto ``rad`` parameters).

Validation collects every problem before raising :class:`ScenarioError`: unknown keys (with a
"did you mean" hint), malformed values, the top-level ranges, and every
:class:`~components.contract.ParameterError` problem from constructing each component class,
each reported with the field path as written, the value and the allowed range.

Derived defaults (applied only where the user did not give the parameter):

* ``epoch_unix`` of every component that declares it, from ``start`` (never given by hand);
* the rules in :data:`DERIVED_DEFAULTS` (orbit drag area from the tether d·L, FLAG O2; the
  environment's latitude band from the orbit inclination).

``--set key=value`` overrides (:func:`parse_override`) use dotted paths
(``tether.length_km=15``, ``dt_s=5``) and replace any other spelling of the same parameter.
"""

from __future__ import annotations

import copy
import datetime as _dt
import difflib
import hashlib
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from components.constants import E_CHARGE, K_B, SECONDS_PER_DAY
from components.contract import Component, EdtsimError, FieldProblem, Kind, ParameterError, Signal

NS_PER_S = 1_000_000_000

GAUSS_SEIDEL = "gauss-seidel"
JACOBI = "jacobi"
MASTERS = (GAUSS_SEIDEL, JACOBI)

EPOCH_PARAMETER = "epoch_unix"
_UNIX_EPOCH = _dt.datetime(1970, 1, 1, tzinfo=_dt.UTC)
START_MIN = _dt.datetime(1900, 1, 1, tzinfo=_dt.UTC)
#: the end of the IGRF-14 coefficient file (its secular variation runs to 2030.0)
START_MAX = _dt.datetime(2030, 1, 1, 0, 0, 0, tzinfo=_dt.UTC)
DEFAULT_START = "1980-04-15T00:00:00Z"
DEFAULT_DURATION_S = SECONDS_PER_DAY
DEFAULT_DT_S = 10.0
DT_MIN_S = 1e-3
DT_MAX_S = 3600.0
DURATION_MAX_S = 3660.0 * SECONDS_PER_DAY  # ten years
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


# --------------------------------------------------------------------------------------
# Unit suffixes
# --------------------------------------------------------------------------------------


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
_SUFFIXES_BY_LENGTH = sorted(SUFFIXES, key=lambda s: -len(s.suffix))


def suffixes_for_unit(unit: str) -> list[Suffix]:
    return [s for s in SUFFIXES if s.si_unit == unit]


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


class ScenarioError(EdtsimError, ValueError):
    """A scenario is invalid; :attr:`problems` lists every problem at once."""

    def __init__(self, problems: Sequence[FieldProblem], source: str | None = None):
        self.problems = list(problems)
        self.source = source
        where = f" {source}" if source else ""
        lines = "\n".join(f"  - {p}" for p in self.problems)
        n = len(self.problems)
        super().__init__(f"invalid scenario{where} ({n} problem{'s' if n != 1 else ''}):\n{lines}")


# --------------------------------------------------------------------------------------
# Derived defaults
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DerivedDefault:
    """``target = fn(*sources)`` when ``target`` is declared but not given.

    Targets and sources are ``"component.parameter"``; a rule whose target or sources are
    not declared by the loaded component classes is skipped.
    """

    target: str
    sources: tuple[str, ...]
    fn: Callable[..., Any]
    doc: str


def _drag_area(diameter: float, length: float) -> float:
    return diameter * length


def _band_from_inclination(inclination: float) -> float:
    # A circular orbit reaches geocentric latitudes |φ| ≤ i (≤ 180° − i when retrograde); the
    # environment's daily grids add one lattice step of margin and widen themselves if needed.
    return max(0.0, min(abs(inclination), math.pi - abs(inclination), 0.5 * math.pi))


#: The derived cross-component defaults, applied in this order.
DERIVED_DEFAULTS: tuple[DerivedDefault, ...] = (
    DerivedDefault(
        "orbit.drag_area",
        ("tether.diameter", "tether.length"),
        _drag_area,
        "orbit drag area A⊥ = tether diameter × length (FLAG O2: d·L, 40 m² for 2 mm × 20 km)",
    ),
    DerivedDefault(
        "environment.frame",
        ("orbit.frame",),
        str,
        "the environment's Sun uses the orbit's frame (thesis or inertial)",
    ),
    DerivedDefault(
        "environment.band_latitude",
        ("orbit.initial_inclination",),
        _band_from_inclination,
        "half-width of the environment's latitude band = the orbit inclination (180° − i if retrograde)",
    ),
)


# --------------------------------------------------------------------------------------
# The scenario
# --------------------------------------------------------------------------------------

ParamItems = tuple[tuple[str, Any], ...]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; every component parameter resolved to its SI value.

    Frozen and hashable (the parameters are stored as nested tuples).  :meth:`canonical`
    gives the plain-dict form that is echoed in ``summary.json``, written as
    ``scenario.yaml`` and hashed by :meth:`digest`; loading the canonical form again gives
    an equal scenario.
    """

    name: str
    description: str
    start: str
    epoch_unix: float
    duration_s: float
    dt_s: float
    master: str
    record: bool
    params: tuple[tuple[str, ParamItems], ...]
    analysis: ParamItems = ()
    #: design-point target (edtsim.design_point), normalised; () = none
    target: ParamItems = ()
    source: str | None = field(default=None, compare=False)

    # --- time ---------------------------------------------------------------------------

    @property
    def dt_ns(self) -> int:
        return int(round(self.dt_s * NS_PER_S))

    @property
    def duration_ns(self) -> int:
        return int(round(self.duration_s * NS_PER_S))

    @property
    def n_steps(self) -> int:
        """Macro steps: the run ends at the first step boundary at or after the duration."""
        return -(-self.duration_ns // self.dt_ns)

    @property
    def end_s(self) -> float:
        return self.n_steps * self.dt_ns / NS_PER_S

    # --- parameters ---------------------------------------------------------------------

    @property
    def components(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.params)

    def params_of(self, component: str) -> dict[str, Any]:
        """Every declared parameter of ``component`` (SI), ready for ``Cls(**params)``."""
        for name, items in self.params:
            if name == component:
                return dict(items)
        raise KeyError(f"scenario has no component {component!r}; it has {list(self.components)}")

    # --- canonical form -----------------------------------------------------------------

    def canonical(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "start": self.start,
            "duration_s": self.duration_s,
            "dt_s": self.dt_s,
            "master": self.master,
            "record": self.record,
        }
        for comp, items in self.params:
            out[comp] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in items if k != EPOCH_PARAMETER}
        if self.analysis:
            out[ANALYSIS_SECTION] = dict(self.analysis)
        if self.target:
            out[TARGET_SECTION] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.target}
        return out

    def analysis_params(self) -> dict[str, dict[str, Any]]:
        """``component → parameters`` plus the ``analysis`` overrides, for the SummaryAccumulator."""
        out = {name: dict(items) for name, items in self.params}
        if self.analysis:
            out[ANALYSIS_SECTION] = dict(self.analysis)
        return out

    def to_json(self) -> str:
        return json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))

    def to_yaml(self) -> str:
        header = (
            f"# canonical form of scenario {self.name!r} (edtsim): every parameter in SI units,\n"
            f"# defaults and derived values included; epoch_unix of every component = start\n"
        )
        return header + yaml.safe_dump(self.canonical(), sort_keys=False, default_flow_style=False, width=100)

    def digest(self) -> str:
        """SHA-256 of the canonical JSON (key order independent): a cache key."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()

    def with_overrides(self, overrides: Sequence[str], classes: Mapping[str, type[Component]] | None = None):
        """A new scenario: this one's canonical form with ``--set`` overrides applied."""
        return scenario_from_dict(self.canonical(), overrides=overrides, classes=classes, source=self.source)


# --------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys (YAML silently keeps the last one)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _default_classes() -> dict[str, type[Component]]:
    from components.contract import component_classes

    return component_classes()


def read_yaml(path: str | Path) -> Any:
    """Parse a YAML file (duplicate keys rejected; empty → ``{}``); :class:`ScenarioError` naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError([FieldProblem("file", str(path), f"cannot be read: {exc.strerror or exc}")]) from None
    try:
        raw = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError([FieldProblem("file", str(path), f"is not valid YAML{where}: {problem}")]) from None
    return {} if raw is None else raw


def load_scenario(
    path: str | Path,
    overrides: Sequence[str] = (),
    classes: Mapping[str, type[Component]] | None = None,
) -> Scenario:
    """Load and validate a scenario file; raise :class:`ScenarioError` listing every problem."""
    return scenario_from_dict(read_yaml(path), overrides=overrides, classes=classes, source=str(path))


def scenarios_dir() -> Path:
    """``scenarios/`` of the source tree (the package is installed editable from the repo)."""
    return Path(__file__).resolve().parent.parent / "scenarios"


BASELINE = "baseline"


def find_scenario(name_or_path: str | Path | None = None) -> Path:
    """A scenario file from a path, or a name in ``scenarios/`` or ``scenarios/examples/``.

    ``None`` means the thesis baseline, ``scenarios/baseline.yaml``.
    """
    if name_or_path is None:
        name_or_path = BASELINE
    path = Path(name_or_path)
    if path.is_file():
        return path
    root = scenarios_dir()
    stem = path.name if path.suffix in (".yaml", ".yml") else f"{path.name}.yaml"
    for candidate in (root / path, root / stem, root / "examples" / stem):
        if candidate.is_file():
            return candidate
    known = sorted(p.stem for p in [*root.glob("*.yaml"), *root.glob("examples/*.yaml")]) if root.is_dir() else []
    allowed = "no such file"
    allowed += f"; known scenario names: {', '.join(known)}" if known else f" (and no scenarios in {root})"
    raise ScenarioError([FieldProblem("scenario", str(name_or_path), allowed)])


def parse_override(text: str) -> tuple[tuple[str, ...], Any]:
    """``"tether.length_km=15"`` → ``(("tether", "length_km"), 15)``; the value is YAML."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError([FieldProblem("--set", text, "must be key=value, e.g. tether.length_km=15")])
    path = tuple(part.strip() for part in key.split("."))
    if any(not p for p in path) or len(path) > 2:
        raise ScenarioError([FieldProblem("--set", text, "key must be 'field' or 'component.parameter'")])
    try:
        parsed = yaml.safe_load(value) if value.strip() else ""
    except yaml.YAMLError:
        parsed = value
    return path, parsed


_DURATION_KEYS = {"duration_s": 1.0, "duration_h": 3600.0, "duration_days": SECONDS_PER_DAY}
ANALYSIS_SECTION = "analysis"
TARGET_SECTION = "target"  # design-point target, validated by edtsim.design_point
#: keys of the ``analysis:`` section whose values are text; all others are numbers
_ANALYSIS_TEXT_KEYS = frozenset({"battery_model", "anode"})
_TOP_KEYS = (
    "name",
    "description",
    "start",
    *_DURATION_KEYS,
    "dt_s",
    "master",
    "record",
    ANALYSIS_SECTION,
    TARGET_SECTION,
)


def _analysis_parameters() -> Mapping[str, str]:
    from edtsim.analysis import ANALYSIS_PARAMETERS

    return ANALYSIS_PARAMETERS


def _base_of(key: str, declared: Mapping[str, Signal]) -> tuple[str, Suffix | None] | None:
    """Resolve a section key to (declared parameter, suffix or None), or None if unknown."""
    if key in declared:
        return key, None
    for sfx in _SUFFIXES_BY_LENGTH:
        if key.endswith(sfx.suffix):
            base = key[: -len(sfx.suffix)]
            if base in declared:
                unit = declared[base].unit
                for candidate in SUFFIXES:
                    if candidate.suffix == sfx.suffix and candidate.si_unit == unit:
                        return base, candidate
                return base, sfx  # suffix exists but does not fit this unit (reported later)
    return None


def _apply_overrides(raw: dict, overrides: Sequence[str], classes: Mapping[str, type[Component]]) -> None:
    problems: list[FieldProblem] = []
    for text in overrides:
        try:
            path, value = parse_override(text)
        except ScenarioError as exc:
            problems.extend(exc.problems)
            continue
        if len(path) == 1:
            key = path[0]
            if key in _DURATION_KEYS:
                for other in _DURATION_KEYS:
                    raw.pop(other, None)
            raw[key] = value
            continue
        comp, key = path
        section = raw.get(comp)
        if section is None:
            section = raw[comp] = {}
        if not isinstance(section, dict):
            problems.append(FieldProblem(comp, section, "must be a mapping of parameter: value"))
            continue
        cls = classes.get(comp)
        if cls is not None:
            declared = cls.parameters()
            resolved = _base_of(key, declared)
            if resolved is not None:
                for other in list(section):
                    other_resolved = _base_of(other, declared)
                    if other_resolved is not None and other_resolved[0] == resolved[0]:
                        del section[other]
        section[key] = value
    if problems:
        raise ScenarioError(problems)


def did_you_mean(word: Any, candidates: Sequence[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest candidate to ``word`` (difflib, cutoff 0.6), or ``""``."""
    close = difflib.get_close_matches(str(word), list(candidates), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def _unknown_key_hint(key: str, declared: Mapping[str, Signal]) -> str:
    for sfx in _SUFFIXES_BY_LENGTH:
        if key.endswith(sfx.suffix):
            base = key[: -len(sfx.suffix)]
            close = difflib.get_close_matches(base, list(declared), n=1, cutoff=0.6)
            if close:
                return f"; did you mean '{close[0]}{sfx.suffix}'?"
    return did_you_mean(key, list(declared))


def _parse_start(value: Any) -> tuple[_dt.datetime | None, str | None]:
    if isinstance(value, _dt.datetime):
        when = value
    elif isinstance(value, _dt.date):
        when = _dt.datetime(value.year, value.month, value.day)
    elif isinstance(value, str):
        try:
            when = _dt.datetime.fromisoformat(value.strip())
        except ValueError:
            return None, "must be an ISO 8601 UTC time such as 1980-04-15T00:00:00Z"
    else:
        return None, "must be an ISO 8601 UTC time such as 1980-04-15T00:00:00Z"
    if when.tzinfo is None:
        when = when.replace(tzinfo=_dt.UTC)
    when = when.astimezone(_dt.UTC)
    if not START_MIN <= when <= START_MAX:
        return None, "must be between 1900-01-01T00:00:00Z and 2030-01-01T00:00:00Z (IGRF-14 coverage)"
    return when, None


def format_start(when: _dt.datetime) -> str:
    """Canonical ISO 8601 UTC text (``Z`` suffix, microseconds only when non-zero)."""
    fmt = "%Y-%m-%dT%H:%M:%S.%f" if when.microsecond else "%Y-%m-%dT%H:%M:%S"
    return when.strftime(fmt) + "Z"


def epoch_of(when: _dt.datetime) -> float:
    """Seconds since 1970-01-01T00:00:00Z (negative before 1970), exact to the microsecond."""
    delta = when - _UNIX_EPOCH
    return delta.days * SECONDS_PER_DAY + delta.seconds + delta.microseconds * 1e-6


def parse_number(value: Any) -> float | None:
    """A real number from YAML (also ``"1e5"``, which YAML 1.1 reads as a string)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value.strip())
        except ValueError:
            return None
    return None


def _convert(sig: Signal, value: Any, sfx: Suffix | None) -> tuple[Any, str | None]:
    """Apply a suffix conversion (and number coercion) to one value; (value, problem)."""
    if sig.kind in (Kind.STRING, Kind.BOOLEAN):
        if sfx is not None:
            return value, f"a unit suffix cannot apply to a {sig.kind.value} parameter"
        return value, None
    factor = 1.0 if sfx is None else sfx.factor
    if sig.is_vector:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            return value, f"must be a list of three numbers [{sig.unit}]"
        comps = [parse_number(v) for v in value]
        if any(c is None for c in comps):
            return value, f"must be a list of three numbers [{sig.unit}]"
        return tuple(c * factor for c in comps), None
    number = parse_number(value)
    if number is None:
        return value, f"must be a number [{sig.unit}]" if sig.unit else "must be a number"
    if sfx is None and not isinstance(value, str):
        return value, None  # leave ints as ints: the contract checks integer parameters
    converted = number * factor
    if sig.kind is Kind.INTEGER and math.isfinite(converted) and converted == int(converted):
        return int(converted), None
    return converted, None


def scenario_from_dict(
    raw: Mapping[str, Any],
    overrides: Sequence[str] = (),
    classes: Mapping[str, type[Component]] | None = None,
    source: str | None = None,
) -> Scenario:
    """Validate a scenario given as a dict (parsed YAML); see the module docstring."""
    if classes is None:
        classes = _default_classes()
    if not isinstance(raw, Mapping):
        raise ScenarioError([FieldProblem("scenario", raw, "must be a mapping of field: value")], source)
    raw = copy.deepcopy(dict(raw))
    try:
        _apply_overrides(raw, overrides, classes)
    except ScenarioError as exc:
        raise ScenarioError(exc.problems, source) from None

    problems: list[FieldProblem] = []
    known_top = list(_TOP_KEYS) + list(classes)
    for key in raw:
        if not isinstance(key, str) or key not in known_top:
            problems.append(FieldProblem(str(key), raw[key], "unknown field" + did_you_mean(str(key), known_top)))

    # --- top-level fields ---
    default_name = Path(source).stem if source else "scenario"
    name = raw.get("name", default_name)
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        problems.append(FieldProblem("name", name, "must be 1–64 characters of letters, digits, '_', '-', '.'"))
    description = raw.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        problems.append(FieldProblem("description", description, "must be text"))

    when, problem = _parse_start(raw.get("start", DEFAULT_START))
    if problem:
        shown = raw.get("start")
        if isinstance(shown, (_dt.datetime, _dt.date)):
            shown = shown.isoformat()  # YAML parses timestamps: show what was written
        problems.append(FieldProblem("start", shown, problem))

    given = [k for k in _DURATION_KEYS if k in raw]
    duration_s = DEFAULT_DURATION_S
    if len(given) > 1:
        problems.append(FieldProblem(given[1], raw[given[1]], f"give only one of {list(_DURATION_KEYS)}"))
    elif given:
        key = given[0]
        value = parse_number(raw[key])
        if value is None:
            problems.append(FieldProblem(key, raw[key], "must be a number"))
        else:
            duration_s = value * _DURATION_KEYS[key]
            if not (0.0 < duration_s <= DURATION_MAX_S):
                hi = DURATION_MAX_S / _DURATION_KEYS[key]
                problems.append(FieldProblem(key, raw[key], f"must be in (0, {hi:g}]"))

    dt_raw = raw.get("dt_s", DEFAULT_DT_S)
    dt_s = parse_number(dt_raw)
    if dt_s is None or not (DT_MIN_S <= dt_s <= DT_MAX_S):
        problems.append(FieldProblem("dt_s", dt_raw, f"must be in [{DT_MIN_S:g}, {DT_MAX_S:g}] s"))
        dt_s = DEFAULT_DT_S
    elif abs(round(dt_s * NS_PER_S) - dt_s * NS_PER_S) > 1e-3:
        problems.append(FieldProblem("dt_s", dt_raw, "must be a whole number of nanoseconds"))
    elif dt_s > duration_s and not any(p.field in _DURATION_KEYS for p in problems):
        problems.append(FieldProblem("dt_s", dt_raw, f"must not exceed the duration ({duration_s:g} s)"))

    master = raw.get("master", GAUSS_SEIDEL)
    if master not in MASTERS:
        problems.append(FieldProblem("master", master, f"must be one of {list(MASTERS)}"))
    record = raw.get("record", True)
    if not isinstance(record, bool):
        problems.append(FieldProblem("record", record, "must be true or false"))

    # --- component sections: keys → SI values ---
    explicit: dict[str, dict[str, Any]] = {}
    spelled: dict[str, dict[str, tuple[str, Any]]] = {}  # comp → param → (key as written, value as written)
    for comp, cls in classes.items():
        section = raw.get(comp)
        explicit[comp] = {}
        spelled[comp] = {}
        if section is None:
            continue
        if not isinstance(section, Mapping):
            problems.append(FieldProblem(comp, section, "must be a mapping of parameter: value"))
            continue
        declared = cls.parameters()
        for key, value in section.items():
            path = f"{comp}.{key}"
            resolved = _base_of(str(key), declared)
            if resolved is None:
                problems.append(FieldProblem(path, value, "unknown parameter" + _unknown_key_hint(str(key), declared)))
                continue
            base, sfx = resolved
            sig = declared[base]
            if sfx is not None and sfx.si_unit != sig.unit:
                ok = [s.suffix for s in suffixes_for_unit(sig.unit)]
                allowed = f"suffix {sfx.suffix} converts to {sfx.si_unit}, but {comp}.{base} is in {sig.unit or '—'}"
                allowed += f"; use {base}" + (f" or one of {ok}" if ok else "")
                problems.append(FieldProblem(path, value, allowed))
                continue
            if base == EPOCH_PARAMETER:
                problems.append(FieldProblem(path, value, "is set from the top-level 'start'; give start instead"))
                continue
            if base in spelled[comp]:
                first = spelled[comp][base][0]
                problems.append(FieldProblem(path, value, f"{comp}.{base} is already given as {first}"))
                continue
            converted, problem = _convert(sig, value, sfx)
            if problem:
                problems.append(FieldProblem(path, value, problem))
                continue
            explicit[comp][base] = converted
            spelled[comp][base] = (path, value)

    # --- analysis overrides (figures of the systems analysis, edtsim.analysis) ---
    analysis: dict[str, Any] = {}
    section = raw.get(ANALYSIS_SECTION)
    if section is not None and not isinstance(section, Mapping):
        problems.append(FieldProblem(ANALYSIS_SECTION, section, "must be a mapping of figure: value"))
    elif section:
        allowed_keys = _analysis_parameters()
        for key, value in section.items():
            path = f"{ANALYSIS_SECTION}.{key}"
            if key not in allowed_keys:
                problems.append(
                    FieldProblem(path, value, "unknown analysis figure" + did_you_mean(str(key), list(allowed_keys)))
                )
            elif key in _ANALYSIS_TEXT_KEYS:
                if not isinstance(value, str):
                    problems.append(FieldProblem(path, value, f"must be text ({allowed_keys[key]})"))
                else:
                    analysis[key] = value
            else:
                number = parse_number(value)
                if number is None or not math.isfinite(number) or number < 0.0:
                    problems.append(FieldProblem(path, value, f"must be a number ≥ 0 ({allowed_keys[key]})"))
                else:
                    analysis[key] = number

    # --- design-point target (edtsim.design_point) ---
    target: dict[str, Any] = {}
    if raw.get(TARGET_SECTION) is not None:
        from edtsim.design_point import validate_target_section

        target, target_problems = validate_target_section(raw[TARGET_SECTION])
        problems.extend(target_problems)

    # --- derived defaults ---
    epoch = epoch_of(when) if when is not None else epoch_of(_parse_start(DEFAULT_START)[0])
    for comp, cls in classes.items():
        if EPOCH_PARAMETER in cls.parameters():
            explicit[comp][EPOCH_PARAMETER] = epoch

    def current(ref: str) -> Any:
        comp, par = ref.split(".")
        if par in explicit[comp]:
            return explicit[comp][par]
        return classes[comp].parameters()[par].start

    for rule in DERIVED_DEFAULTS:
        comp, par = rule.target.split(".")
        if not all(_declared(classes, r) for r in (rule.target, *rule.sources)):
            continue
        if par in explicit[comp]:
            continue
        try:
            explicit[comp][par] = rule.fn(*(current(r) for r in rule.sources))
        except (TypeError, ValueError, ArithmeticError):
            continue  # a bad source value is reported by the source's own validation

    # --- construct each component: collect ParameterError problems ---
    resolved_params: list[tuple[str, ParamItems]] = []
    for comp, cls in classes.items():
        try:
            instance = cls(**explicit[comp])
        except ParameterError as exc:
            for p in exc.problems:
                key, given_value = spelled[comp].get(p.field, (f"{comp}.{p.field}", p.value))
                value = given_value
                if given_value != p.value and not isinstance(given_value, str):
                    value = f"{given_value!r} (= {p.value!r} {cls.parameters().get(p.field, _NOSIG).unit})".strip()
                if p.field not in spelled[comp] and p.field in explicit[comp]:
                    key = f"{comp}.{p.field} (derived)"
                problems.append(FieldProblem(key, value, p.allowed))
            continue
        resolved_params.append((comp, tuple((k, instance.params[k]) for k in cls.parameters())))

    if problems:
        raise ScenarioError(problems, source)
    return Scenario(
        name=name,
        description=description,
        start=format_start(when),
        epoch_unix=epoch,
        duration_s=float(duration_s),
        dt_s=float(dt_s),
        master=master,
        record=record,
        params=tuple(resolved_params),
        analysis=tuple(analysis.items()),
        target=tuple(target.items()),
        source=source,
    )


def _declared(classes: Mapping[str, type[Component]], ref: str) -> bool:
    comp, _, par = ref.partition(".")
    return comp in classes and par in classes[comp].parameters()


class _NoSignal:
    unit = ""


_NOSIG = _NoSignal()


# --------------------------------------------------------------------------------------
# Documentation
# --------------------------------------------------------------------------------------


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def describe_markdown(classes: Mapping[str, type[Component]] | None = None) -> str:
    """Markdown tables of every scenario field (generated from the declarations)."""
    if classes is None:
        classes = _default_classes()
    lines = [
        "## Top-level fields",
        "",
        "| field | unit | default | allowed | description |",
        "| --- | --- | --- | --- | --- |",
        "| `name` | — | file name | 1–64 of `A-Za-z0-9_.-` | run directory prefix, summary title |",
        "| `description` | — | empty | text | free text |",
        f"| `start` | UTC | `{DEFAULT_START}` | 1900-01-01 … 2030-01-01 | ISO 8601 epoch; sets `epoch_unix` of "
        "every component |",
        "| `duration_days` / `duration_h` / `duration_s` | d / h / s | 1 day | (0, 3660 d] | simulated time; the "
        "run ends at the first step boundary at or after it |",
        f"| `dt_s` | s | {DEFAULT_DT_S:g} | [{DT_MIN_S:g}, {DT_MAX_S:g}], whole ns | macro step |",
        f"| `master` | — | `{GAUSS_SEIDEL}` | {', '.join(f'`{m}`' for m in MASTERS)} | master algorithm |",
        "| `record` | — | `true` | bool | write `run.mcap` |",
        "",
        "## Unit suffixes",
        "",
        "| suffix | onto parameters in | factor | meaning |",
        "| --- | --- | --- | --- |",
    ]
    for s in SUFFIXES:
        lines.append(f"| `{s.suffix}` | {s.si_unit} | {s.factor:.10g} | {s.meaning} |")
    lines += ["", "## Derived defaults", ""]
    lines.append(f"* `{EPOCH_PARAMETER}` of every component that declares it ← `start` (never given by hand).")
    for rule in DERIVED_DEFAULTS:
        lines.append(f"* `{rule.target}` ← {', '.join(f'`{s}`' for s in rule.sources)}: {rule.doc}.")
    derived = {rule.target for rule in DERIVED_DEFAULTS}
    for comp, cls in classes.items():
        lines += [
            "",
            f"## `{comp}:`",
            "",
            "| key | unit | default | allowed | suffixes | FLAG | description |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for sig in cls.parameters().values():
            if sig.choices is not None:
                allowed = ", ".join(f"`{c}`" for c in sig.choices)
            elif sig.kind is Kind.BOOLEAN:
                allowed = "bool"
            elif sig.min is not None or sig.max is not None:
                lo = "-inf" if sig.min is None else _fmt(float(sig.min))
                hi = "inf" if sig.max is None else _fmt(float(sig.max))
                allowed = f"[{lo}, {hi}]"
            else:
                allowed = "any" if sig.kind is not Kind.STRING else "text"
            sfx = ", ".join(f"`{s.suffix}`" for s in suffixes_for_unit(sig.unit) if s.factor != 1.0) or "—"
            default = _fmt(sig.start)
            if sig.name == EPOCH_PARAMETER:
                allowed, sfx, default = "from `start`", "—", "`start`"
            elif f"{comp}.{sig.name}" in derived:
                default = f"derived ({_fmt(sig.start)})"
            desc = sig.description.replace("|", "\\|")
            lines.append(
                f"| `{sig.name}` | {sig.unit or '—'} | {default} | {allowed} | {sfx} | {sig.flag or ''} | {desc} |"
            )
    return "\n".join(lines) + "\n"


DESCRIBE_HEADER = """# Scenarios

Generated by `edtsim validate --describe` from the component declarations
(`edtsim/scenario.py`, `components/*.py`); do not edit by hand.

A scenario is a YAML file: a few top-level fields and one section per component
(`orbit:`, `environment:`, `controller:`, `tether:`, `power:`). Run one with
`edtsim run SCENARIO`; check one with `edtsim validate SCENARIO`. SCENARIO is a path or a
name in `scenarios/` or `scenarios/examples/`; without one, `edtsim run` runs
`scenarios/baseline.yaml` (the thesis baseline), found next to the installed package
(editable install of the repository).

```yaml
name: baseline
start: 1980-04-15T00:00:00Z      # ISO 8601, UTC
duration_days: 1
dt_s: 10
master: gauss-seidel
record: true
orbit:
  initial_altitude_km: 300       # parameter initial_altitude [m] with suffix _km
tether:
  length_km: 20
```

Rules:

* The keys of a component section are its declared parameter names (SI units, tables
  below), or a name plus a **unit suffix** that is converted once at load time. A suffix is
  accepted only onto a parameter declared in the suffix's SI unit (`_deg` only onto `rad`).
  Giving the same parameter twice (`length` and `length_km`) is an error.
* **Every problem is reported at once**, each with its field path, the value and the allowed
  range; unknown keys get a "did you mean" hint. `edtsim` exits with status 2.
* Numbers such as `1e5` are accepted (YAML 1.1 would read them as text).
* **Overrides**: `--set key=value` with a dotted path (`--set tether.length_km=15`,
  `--set dt_s=5`); the value is YAML. An override replaces every other spelling of the same
  parameter. `edtsim run --days N --dt S --master M` are shorthands.
* **Canonical form**: every run writes `scenario.yaml` with every parameter of every
  component in SI (defaults and derived values included; `epoch_unix` left to `start`);
  it loads back to the same scenario, and its SHA-256 (`scenario_digest` in `summary.json`)
  identifies the run's inputs.
* The run ends at the first macro-step boundary at or after the duration
  (`ceil(duration / dt)` steps).

"""


def describe_page(classes: Mapping[str, type[Component]] | None = None) -> str:
    """docs/scenarios.md: the format, the suffixes and every parameter of every component."""
    return DESCRIBE_HEADER + describe_markdown(classes)
