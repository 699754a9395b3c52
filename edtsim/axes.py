"""Readable figure axes, shared by the run report and the sweep figures.

* :func:`column_label` turns a parameter or summary column (``power.mean_load_W``,
  ``tether.diameter_mm``, ``operating_point.current``) into an axis label with its name and
  unit (``power: mean load [W]``, ``tether diameter [mm]``, ``operating point: current [A]``):
  the unit from the key's suffix, else from the component declaration.
* :func:`readable_limits` keeps an axis from magnifying floating-point noise: a series that is
  constant to within :data:`MIN_REL_SPAN` of its magnitude (a constant-power set point held to
  1e-12) is drawn in a band of that width around its value, with plain tick labels (no offset),
  instead of ticks such as ``20.00009997472690``.
* :func:`axes_record` is what a figure's manifest lists for one axes (title, labels, the tick
  labels as drawn, the offset text), which the tests check.
"""

from __future__ import annotations

import math
from typing import Any

from components.registry import component_classes

#: narrowest y span drawn, relative to the magnitude of the data (0.1 %)
MIN_REL_SPAN = 1e-3

#: key suffix → unit shown (longest first)
_UNITS = (
    ("_W_per_kg", "W/kg"),
    ("_W_per_N", "W/N"),
    ("_kg_per_N", "kg/N"),
    ("_km_per_day", "km/day"),
    ("_m_per_s", "m/s"),
    ("_kWh", "kWh"),
    ("_Wh", "Wh"),
    ("_kW", "kW"),
    ("_W", "W"),
    ("_kV", "kV"),
    ("_V", "V"),
    ("_mA", "mA"),
    ("_A", "A"),
    ("_mN", "mN"),
    ("_N", "N"),
    ("_kg", "kg"),
    ("_km", "km"),
    ("_mm", "mm"),
    ("_cm", "cm"),
    ("_m", "m"),
    ("_K", "K"),
    ("_days", "days"),
    ("_h", "h"),
    ("_min", "min"),
    ("_s", "s"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_pct", "%"),
    ("_J", "J"),
    ("_ohm", "Ω"),
)
#: sections of a summary or fixed-condition table whose fields are outputs of a component
_SECTION_COMPONENT = {"operating_point": "tether"}
_DIMENSIONLESS = ("efficiency", "eccentricity", "fraction", "ratio", "state_of_charge")


def _declared_unit(section: str, name: str) -> str | None:
    classes = component_classes()
    cls = classes.get(_SECTION_COMPONENT.get(section, section))
    if cls is None:
        return None
    for signals in (cls.parameters(), cls.output_signals()):
        if name in signals:
            return signals[name].unit or "1"
    return None


def column_label(column: str) -> str:
    """``name [unit]`` of a sweep column; ``label.*`` columns (categories) have no unit."""
    section, _, field = column.rpartition(".")
    if section == "label":
        return field.replace("_", " ")
    unit = None
    for suffix, shown in _UNITS:
        if field.endswith(suffix) and len(field) > len(suffix):
            field, unit = field[: -len(suffix)], shown
            break
    if unit is None:
        unit = _declared_unit(section, field)
    if unit is None and any(field.endswith(d) for d in _DIMENSIONLESS):
        unit = "1"
    words = field.replace("_", " ")
    classes = component_classes()
    if section in classes and field in classes[section].parameters():
        name = f"{section} {words}"  # a parameter: "tether diameter"
    elif section:
        name = f"{section.replace('_', ' ').replace('.', ' ')}: {words}"
    else:
        name = words
    shown = "–" if unit == "1" else unit
    return f"{name} [{shown}]" if unit is not None else name


def readable_limits(ax, axis: str = "y") -> None:
    """Widen a nearly constant axis to :data:`MIN_REL_SPAN` of its magnitude; plain tick labels."""
    if (ax.get_yscale() if axis == "y" else ax.get_xscale()) != "linear":
        return
    ax.ticklabel_format(axis=axis, useOffset=False)
    data = _data_range(ax, axis)
    if data is None:
        return
    center = 0.5 * (data[0] + data[1])
    half = 0.5 * MIN_REL_SPAN * abs(center)
    if data[1] - data[0] < 2 * half:
        (ax.set_ylim if axis == "y" else ax.set_xlim)(center - half, center + half)


def _data_range(ax, axis: str) -> tuple[float, float] | None:
    values: list[float] = []
    for line in ax.get_lines():
        data = line.get_ydata() if axis == "y" else line.get_xdata()
        values.extend(float(v) for v in data if math.isfinite(float(v)))
    if not values:
        return None
    return min(values), max(values)


def axes_record(ax) -> dict[str, Any]:
    """Title, labels, tick labels as drawn and offset texts of one (drawn) axes."""
    return {
        "title": ax.get_title(),
        "xlabel": ax.get_xlabel(),
        "ylabel": ax.get_ylabel(),
        "xticks": _shown_ticks(ax.get_xticks(), ax.get_xticklabels(), ax.get_xlim()),
        "yticks": _shown_ticks(ax.get_yticks(), ax.get_yticklabels(), ax.get_ylim()),
        "offsets": [ax.xaxis.get_offset_text().get_text(), ax.yaxis.get_offset_text().get_text()],
    }


def _shown_ticks(positions, labels, limits) -> list[str]:
    """The tick labels inside the view limits (matplotlib also lists the ones just outside)."""
    lo, hi = sorted(limits)
    eps = 1e-9 * max(abs(lo), abs(hi), 1e-300)
    return [t.get_text() for p, t in zip(positions, labels) if t.get_visible() and lo - eps <= p <= hi + eps]
