"""``edtsim report RUN.mcap``: PNG plots and a one-page HTML report, from the recording alone.

Everything comes out of the MCAP file (:class:`edtsim.replay.Recording`): the time
histories from its channels, the summary from its ``summary`` metadata record (recomputed
with :class:`edtsim.analysis.SummaryAccumulator` from the recorded scenario and samples when
the file has none), the scenario and the run record from their metadata records.

Figures (each written only when the signals it needs were recorded; the time axis is in
s, min, h or days depending on the run length; eclipse intervals are shaded grey):

======================  =========================================================================
``voltage.png``         induced voltage V_ind (eq. 2b), kV
``power.png``           load power generated P = I²R_L, power delivered to the bus, and the
                        battery-leveled line P_D = η_reg⟨P⟩ of the summary (eq. 137), kW
``current.png``         circuit current I, A
``efficiency.png``      efficiency V_load/V_ind (generator) or F·v/(I·V_PS) (thruster), %
``anode.png``           anode drop ΔV_A (contactor φ0, or bare tip potential), V
``collection.png``      contactor cloud radius r1, m, and/or bare collecting length, km
``thermal.png``         tether temperature, K, and resistance R_T(T), Ω (eqs 85, 97)
``thruster.png``        thrust |F|, N, and supply power I·V_PS, kW (thruster and mixed runs)
``orbit.png``           semimajor axis (km), eccentricity, inclination, node Ω and argument of
                        perigee ω (deg, unwrapped through 0/360°)
``mass.png``            mass breakdown of §11.2 (tether, regulator, battery, anode, cathode,
                        misc., solar array), kg, as a bar chart
======================  =========================================================================

Every axis carries its unit.  ``index.html`` shows the run (status, interrupted time), the
key figures, every figure, the whole summary and the canonical scenario; ``report.json`` is a
manifest listing each figure with, per axes, its labels and the number of plotted lines
(counted from the Matplotlib figure itself), which the tests check.  Matplotlib is used
through its object API on the Agg canvas (no pyplot state, safe in any thread).
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from components.contract import NS_PER_S, EdtsimError
from edtsim.analysis import STRATEGY_CATEGORY, SummaryAccumulator
from edtsim.axes import axes_record, readable_limits
from edtsim.replay import Recording, Series
from edtwire.topics import topic_name

INDEX_FILE = "index.html"
MANIFEST_FILE = "report.json"
DEG = 180.0 / math.pi


class ReportError(EdtsimError, ValueError):
    """The recording cannot be reported (no samples, no time axis, …)."""


@dataclass
class AxesInfo:
    """One axes of a figure: labels and what was drawn on it."""

    title: str
    xlabel: str
    ylabel: str
    lines: int
    labels: list[str]
    bars: int = 0
    xticks: list[str] = field(default_factory=list)
    yticks: list[str] = field(default_factory=list)
    offsets: list[str] = field(default_factory=list)


@dataclass
class FigureInfo:
    """One written figure."""

    name: str
    file: str
    title: str
    caption: str
    axes: list[AxesInfo]
    signals: list[str] = field(default_factory=list)


@dataclass
class Report:
    """What :func:`make_report` wrote."""

    out_dir: Path
    html: Path
    manifest: Path
    figures: list[FigureInfo]
    skipped: dict[str, str]
    summary: dict[str, Any]
    summary_source: str


# --------------------------------------------------------------------------------------
# Data
# --------------------------------------------------------------------------------------


def _time_unit(duration_s: float) -> tuple[float, str]:
    if duration_s <= 120.0:
        return 1.0, "s"
    if duration_s <= 2 * 3600.0:
        return 60.0, "min"
    if duration_s <= 3 * 86400.0:
        return 3600.0, "h"
    return 86400.0, "days"


class RunData:
    """The recorded columns a report needs, keyed ``"component.signal"``."""

    def __init__(self, recording: Recording) -> None:
        self.recording = recording
        self.series: dict[str, Series] = {}
        keys = {}
        for topic in recording.topics:
            parts = topic.split("/")
            if len(parts) == 4 and parts[1] == "edt" and topic == topic_name(parts[2], parts[3]):
                keys[topic] = f"{parts[2]}.{parts[3]}"
        decodable = [t for t in keys if recording.topics[t].msg_type in _DECODABLE]
        for topic, s in recording.series(decodable).items():
            if len(s):
                self.series[keys[topic]] = s
        if not self.series:
            raise ReportError(f"{recording.path}: no recorded edtsim signal samples to report")
        t_ns = max((s.t_ns for s in self.series.values()), key=len)
        self.t_ns = t_ns
        self.duration_s = float(t_ns[-1] - t_ns[0]) / NS_PER_S if len(t_ns) else 0.0
        self.time_scale, self.time_unit = _time_unit(self.duration_s)

    def has(self, *keys: str) -> bool:
        return all(k in self.series for k in keys)

    def t(self, key: str) -> np.ndarray:
        return self.series[key].t_ns / NS_PER_S / self.time_scale

    def y(self, key: str) -> np.ndarray:
        return np.asarray(self.series[key].values, dtype=float)

    @property
    def xlabel(self) -> str:
        return f"time since start [{self.time_unit}]"

    def eclipse_spans(self) -> list[tuple[float, float]]:
        """(start, end) of the eclipse intervals, in the time unit of the x axis."""
        if not self.has("environment.in_eclipse"):
            return []
        t = self.t("environment.in_eclipse")
        e = np.asarray(self.series["environment.in_eclipse"].values, dtype=bool)
        spans = []
        i = 0
        n = len(e)
        while i < n:
            if e[i]:
                j = i
                while j + 1 < n and e[j + 1]:
                    j += 1
                spans.append((float(t[i]), float(t[min(j + 1, n - 1)])))
                i = j + 1
            else:
                i += 1
        return spans


_DECODABLE = ("std_msgs/msg/Float64", "std_msgs/msg/Int32", "std_msgs/msg/Bool", "geometry_msgs/msg/Vector3Stamped")


def recompute_summary(recording: Recording, data: RunData) -> dict[str, Any]:
    """The systems-analysis summary from the recorded samples and the recorded scenario."""
    scenario = recording.scenario()
    keys = [k for k, s in data.series.items() if s.msg_type != "geometry_msgs/msg/Vector3Stamped"]
    vectors = [k for k, s in data.series.items() if s.msg_type == "geometry_msgs/msg/Vector3Stamped"]
    n = min(len(data.series[k]) for k in keys + vectors)
    cols = {k: data.series[k].values[:n].tolist() for k in keys}
    for k in vectors:
        cols[k] = [tuple(v) for v in data.series[k].values[:n].tolist()]
    t_ns = data.series[(keys + vectors)[0]].t_ns[:n]
    acc = SummaryAccumulator(scenario.analysis_params(), scenario.dt_s, float(t_ns[0]) / NS_PER_S, signals=cols)
    names = list(cols)
    for i, t in enumerate(t_ns.tolist()):
        acc.add(t / NS_PER_S, {k: cols[k][i] for k in names})
    return dict(acc.summary())


# --------------------------------------------------------------------------------------
# Plotting
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Line:
    """One time history: signal key, legend label, scale applied to the SI values."""

    key: str
    label: str
    scale: float = 1.0
    unwrap: bool = False  # an angle in rad: unwrapped (continuous through 0/2π) before scaling


@dataclass(frozen=True)
class Panel:
    ylabel: str
    lines: tuple[Line, ...]
    title: str = ""
    hlines: tuple[tuple[float, str], ...] = ()


def _new_figure(n_panels: int):
    from matplotlib.figure import Figure  # lazy: optional heavy dependency (plots only)

    height = 1.0 + 2.0 * n_panels if n_panels > 1 else 3.6
    fig = Figure(figsize=(8.0, height), dpi=100)
    _margins(fig, height, top_in=0.45, bottom_in=0.55)
    axes = fig.subplots(n_panels, 1, sharex=True, squeeze=False, gridspec_kw={"hspace": 0.12})[:, 0]
    return fig, list(axes)


def _margins(fig, height_in: float, *, top_in: float, bottom_in: float) -> None:
    """Fixed margins in inches (a constrained layout would double the drawing time)."""
    fig.subplots_adjust(left=0.115, right=0.975, top=1.0 - top_in / height_in, bottom=bottom_in / height_in)


def _axes_info(ax) -> AxesInfo:
    """What was drawn on one axes (after the figure was drawn: tick labels as shown)."""
    labels = [ln.get_label() for ln in ax.get_lines()]
    rec = axes_record(ax)
    return AxesInfo(
        title=rec["title"],
        xlabel=rec["xlabel"],
        ylabel=rec["ylabel"],
        lines=len(ax.get_lines()),
        labels=labels,
        bars=len(ax.containers[0]) if ax.containers else 0,
        xticks=rec["xticks"],
        yticks=rec["yticks"],
        offsets=rec["offsets"],
    )


def _save(fig, out_dir: Path, name: str, title: str, caption: str, signals: Sequence[str], dpi: int) -> FigureInfo:
    file = f"{name}.png"
    fig.savefig(out_dir / file, dpi=dpi)
    info = FigureInfo(name, file, title, caption, [_axes_info(ax) for ax in fig.axes], list(signals))
    return info


def time_history_figure(
    data: RunData,
    out_dir: Path,
    name: str,
    title: str,
    caption: str,
    panels: Sequence[Panel],
    *,
    dpi: int = 100,
) -> FigureInfo:
    """A stack of time-history panels sharing the time axis; returns what was drawn."""
    fig, axes = _new_figure(len(panels))
    spans = data.eclipse_spans()
    signals: list[str] = []
    for ax, panel in zip(axes, panels):
        for a, b in spans:
            ax.axvspan(a, b, color="0.88", lw=0, zorder=0)
        for line in panel.lines:
            y = data.y(line.key)
            y = (np.unwrap(y) if line.unwrap else y) * line.scale
            ax.plot(data.t(line.key), y, label=line.label, lw=1.2)
            signals.append(line.key)
        for value, label in panel.hlines:
            ax.axhline(value, ls="--", lw=1.2, color="k", label=label)
        ax.set_ylabel(panel.ylabel)
        if panel.title:
            ax.set_title(panel.title, fontsize=10)
        ax.grid(True, lw=0.4, alpha=0.6)
        if len(panel.lines) + len(panel.hlines) > 1:
            ax.legend(fontsize=8, loc="best")
        readable_limits(ax)  # no floating-point noise blown up into the ticks (a held set point)
    for ax in axes:
        ax.set_xlabel(data.xlabel)  # on every axes (manifest); shown under the bottom one only
    for ax in axes[:-1]:
        ax.xaxis.label.set_visible(False)
    fig.suptitle(title + (" (grey: eclipse)" if spans else ""), fontsize=11)
    return _save(fig, out_dir, name, title, caption, signals, dpi)


MASS_PARTS = (
    ("tether_kg", "tether"),
    ("regulator_kg", "regulator"),
    ("battery_kg", "battery"),
    ("anode_contactor_kg", "anode contactor"),
    ("cathode_kg", "cathode"),
    ("misc_kg", "misc."),
    ("solar_array_kg", "solar array"),
)


def mass_figure(summary: Mapping[str, Any], out_dir: Path, *, dpi: int = 100) -> FigureInfo | None:
    """Bar chart of the mass breakdown (summary ``mass``, §11.2); None if there is none."""
    from matplotlib.figure import Figure  # lazy: optional heavy dependency (plots only)

    mass = summary.get("mass") or {}
    parts = [(label, float(mass[k])) for k, label in MASS_PARTS if _finite(mass.get(k))]
    if not parts:
        return None
    fig = Figure(figsize=(8.0, 3.8), dpi=100)
    _margins(fig, 3.8, top_in=0.35, bottom_in=0.6)
    ax = fig.subplots()
    labels = [p[0] for p in parts]
    values = [p[1] for p in parts]
    bars = ax.bar(labels, values, color="tab:blue")
    ax.bar_label(bars, fmt="%.0f", fontsize=8)
    ax.set_ylabel("mass [kg]")
    ax.set_xlabel("component")
    total = mass.get("total_kg")
    title = "Mass breakdown" + (f" (total {total:.0f} kg)" if _finite(total) else "")
    ax.set_title(title, fontsize=10)
    ax.grid(True, axis="y", lw=0.4, alpha=0.6)
    caption = "System mass by component (§11.2; FLAGs E3, E4, B2, C2, P3 as in docs/analysis.md)."
    return _save(fig, out_dir, "mass", title, caption, [], dpi)


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _get(d: Mapping[str, Any], path: str) -> Any:
    cur: Any = d
    for part in path.split("."):
        if not isinstance(cur, Mapping) or part not in cur:
            return None
        cur = cur[part]
    return cur


@dataclass(frozen=True)
class FigureSpec:
    name: str
    title: str
    caption: str
    #: the panels for a run; the signals the figure needs are those of its lines
    panels: Callable[[RunData, Mapping[str, Any]], list[Panel]]


def _category(summary: Mapping[str, Any], scenario: Mapping[str, Any] | None) -> str:
    cat = summary.get("category")
    if isinstance(cat, str):
        return cat

    strategy = ((scenario or {}).get("controller") or {}).get("strategy", "max_power")
    return STRATEGY_CATEGORY.get(strategy, "generator")


def _anode_model(scenario: Mapping[str, Any] | None) -> str:
    return ((scenario or {}).get("tether") or {}).get("anode_model", "contactor")


def figure_specs(category: str, anode_model: str) -> list[FigureSpec]:
    """The report's time-history figures for a run of this category and anode model."""
    generating = category in ("generator", "mixed")
    thrusting = category in ("thruster", "mixed")

    def power_panels(data: RunData, summary: Mapping[str, Any]) -> list[Panel]:
        lines = [Line("tether.load_power", "generated P = I²R_L", 1e-3)]
        if data.has("power.bus_power"):
            lines.append(Line("power.bus_power", "delivered to the bus", 1e-3))
        p_d = _get(summary, "power.delivered_W")
        hl = ((p_d * 1e-3, "battery-leveled P_D = η_reg⟨P⟩ (eq. 137)"),) if _finite(p_d) else ()
        return [Panel("power [kW]", tuple(lines), hlines=hl)]

    def collection_panels(data: RunData, summary: Mapping[str, Any]) -> list[Panel]:
        panels = []
        if anode_model in ("contactor", "bare_contactor"):
            panels.append(Panel("cloud radius r1 [m]", (Line("tether.cloud_radius", "cloud radius r1"),)))
        if anode_model in ("bare", "bare_contactor"):
            panels.append(
                Panel("bare collecting length [km]", (Line("tether.bare_collecting_length", "collecting", 1e-3),))
            )
        return panels

    specs = [
        FigureSpec(
            "voltage",
            "Induced voltage",
            "V_ind = |(v × B)·L(T) û_r| (eq. 2b), with the inertial velocity.",
            lambda d, s: [Panel("induced voltage [kV]", (Line("tether.induced_voltage", "V_ind", 1e-3),))],
        ),
    ]
    if generating:
        specs.append(
            FigureSpec(
                "power",
                "Power generated and delivered",
                "Load power P = I²R_L at the regulator input (FLAG K3), the power the regulator delivers, and "
                "the battery-leveled line P_D = η_reg⟨P⟩ of eq. 137 (FLAG E1) from the summary.",
                power_panels,
            )
        )
    specs += [
        FigureSpec(
            "current",
            "Tether current",
            "Circuit (load/cathode) current, all tethers; > 0 along the EMF when generating.",
            lambda d, s: [Panel("current [A]", (Line("tether.current", "I"),))],
        ),
        FigureSpec(
            "efficiency",
            "Efficiency",
            "Generator: V_load/V_ind (eq. 4b); thruster: mechanical/supply power F·v/(I V_PS).",
            lambda d, s: [Panel("efficiency [%]", (Line("tether.efficiency", "η", 100.0),))],
        ),
        FigureSpec(
            "anode",
            "Anode drop",
            "Anode drop ΔV_A: contactor φ0 (§2.3), or the bare tip potential φ_A.",
            lambda d, s: [Panel("anode drop [V]", (Line("tether.anode_drop", "ΔV_A"),))],
        ),
        FigureSpec(
            "collection",
            "Current collection",
            "Contactor ion-cloud radius r1 (eqs 23, 46a) and/or bare collecting length.",
            collection_panels,
        ),
        FigureSpec(
            "thermal",
            "Tether temperature and resistance",
            "Tether temperature (eq. 97) and resistance R_T(T) (eq. 85).",
            lambda d, s: [
                Panel("temperature [K]", (Line("tether.temperature", "T"),)),
                Panel("resistance [Ω]", (Line("tether.resistance", "R_T"),)),
            ],
        ),
    ]
    if thrusting:
        specs.append(
            FigureSpec(
                "thruster",
                "Thrust and supply power",
                "Thrust |F| (FLAG K4: magnitude) and supply power I·V_PS (eq. 4d).",
                lambda d, s: [
                    Panel("thrust [N]", (Line("tether.thrust", "|F|"),)),
                    Panel("supply power [kW]", (Line("tether.supply_power", "P_S = I V_PS", 1e-3),)),
                ],
            )
        )
    specs.append(
        FigureSpec(
            "orbit",
            "Orbital elements",
            "Osculating elements from the equinoctial state (§4.2): a, e, i, node Ω, argument of perigee ω.",
            lambda d, s: [
                Panel("semimajor axis [km]", (Line("orbit.semimajor_axis", "a", 1e-3),)),
                Panel("eccentricity [–]", (Line("orbit.eccentricity", "e"),)),
                Panel("inclination [deg]", (Line("orbit.inclination", "i", DEG),)),
                Panel("node Ω [deg]", (Line("orbit.raan", "Ω", DEG, unwrap=True),)),
                Panel("perigee ω [deg]", (Line("orbit.arg_perigee", "ω", DEG, unwrap=True),)),
            ],
        )
    )
    return specs


# --------------------------------------------------------------------------------------
# HTML
# --------------------------------------------------------------------------------------

#: key figures of the summary: (label, path, unit, scale)
KEY_FIGURES = (
    ("controller strategy", "strategy", "", None),
    ("external components (hardware in the loop)", "run.external_components", "", None),
    ("category", "category", "", None),
    ("mean load power ⟨P⟩", "power.mean_load_W", "kW", 1e-3),
    ("battery-leveled delivered power P_D", "power.delivered_W", "kW", 1e-3),
    ("max / min load power", ("power.max_load_W", "power.min_load_W"), "kW", 1e-3),
    ("mean current", "current.mean_A", "A", 1.0),
    ("max |current|", "current.max_abs_A", "A", 1.0),
    ("mean induced voltage", "induced_voltage.mean_V", "V", 1.0),
    ("mean efficiency", "efficiency.mean", "%", 100.0),
    ("battery capacity", "battery.capacity_Wh", "Wh", 1.0),
    ("total mass", "mass.total_kg", "kg", 1.0),
    ("specific power", "specific_power_W_per_kg", "W/kg", 1.0),
    ("specific mass", "specific_mass_kg_per_kW", "kg/kW", 1.0),
    ("mean thrust", "thrust.mean_N", "N", 1.0),
    ("mean supply power", "supply_power.mean_W", "kW", 1e-3),
    ("power per thrust", "power_per_thrust_W_per_N", "W/N", 1.0),
    ("mass per thrust", "mass_per_thrust_kg_per_N", "kg/N", 1.0),
    ("thruster efficiency", "thruster_efficiency", "%", 100.0),
    ("drag make-up fuel", "drag_makeup_fuel_kg_per_day", "kg/day", 1.0),
    ("fuel-cell break-even", "breakeven_days", "days", 1.0),
    ("semimajor-axis change", "orbit.semimajor_axis_change_km", "km", 1.0),
    ("semimajor-axis rate", "semimajor_axis_rate_km_per_day", "km/day", 1.0),
    ("orbits", "run.orbits", "", 1.0),
)


def _fmt(v: Any, scale: float | None = None) -> str:
    if isinstance(v, list):
        return ", ".join(map(str, v))
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return str(v)
    if isinstance(v, (int, float)):
        x = v * scale if scale is not None else v
        if isinstance(x, float):
            return f"{x:.6g}" if math.isfinite(x) else str(x)
        return str(x)
    return str(v)


def key_figure_rows(summary: Mapping[str, Any]) -> list[tuple[str, str, str]]:
    rows = []
    for label, path, unit, scale in KEY_FIGURES:
        if isinstance(path, tuple):
            vals = [_get(summary, p) for p in path]
            if all(v is not None for v in vals):
                rows.append((label, " / ".join(_fmt(v, scale) for v in vals), unit))
            continue
        v = _get(summary, path)
        if v is not None:
            rows.append((label, _fmt(v, scale), unit))
    return rows


def flat_rows(summary: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Every scalar of the summary as (dotted key, value), the scenario echo left out."""
    rows: list[tuple[str, str]] = []

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(value, (list, tuple)):
            return
        elif value is not None:
            rows.append((prefix, _fmt(value)))

    for key, value in summary.items():
        if key in ("scenario",):
            continue
        walk(key, value)
    return rows


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:1.5em auto;max-width:1180px;color:#222}
h1{font-size:1.5em;margin-bottom:.2em} h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:.9em} td,th{padding:.15em .8em;border-bottom:1px solid #eee;text-align:left}
td.v{text-align:right;font-variant-numeric:tabular-nums} .grid{display:grid;grid-template-columns:1fr 1fr;gap:1em}
figure{margin:0} figure img{width:100%;border:1px solid #ddd} figcaption{font-size:.85em;color:#555}
.banner{padding:.5em 1em;background:#fff3cd;border:1px solid #e0c46c;margin:1em 0}
.failed{background:#f8d7da;border-color:#d9828a} pre{font-size:.8em;background:#f6f6f6;padding:.8em;overflow:auto}
.meta{color:#555;font-size:.9em}
"""


def render_html(
    *,
    title: str,
    meta_rows: Sequence[tuple[str, str]],
    banner: str | None,
    banner_class: str,
    key_rows: Sequence[tuple[str, str, str]],
    figures: Sequence[FigureInfo],
    skipped: Mapping[str, str],
    all_rows: Sequence[tuple[str, str]],
    scenario_yaml: str | None,
    source: str,
) -> str:
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{e(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{e(title)}</h1>",
        f'<p class="meta">Report generated from <code>{e(source)}</code> alone (edtsim report).</p>',
    ]
    if banner:
        out.append(f'<div class="banner {banner_class}">{e(banner)}</div>')
    out.append("<table>")
    out += [f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in meta_rows]
    out.append("</table>")
    out.append("<h2>Key figures</h2><table><tr><th>quantity</th><th>value</th><th>unit</th></tr>")
    out += [f'<tr><td>{e(k)}</td><td class="v">{e(v)}</td><td>{e(u)}</td></tr>' for k, v, u in key_rows]
    out.append("</table>")
    out.append('<h2>Time histories and mass breakdown</h2><div class="grid">')
    for f in figures:
        out.append(
            f'<figure id="{e(f.name)}"><a href="{e(f.file)}"><img src="{e(f.file)}" alt="{e(f.title)}"></a>'
            f"<figcaption><b>{e(f.title)}.</b> {e(f.caption)}</figcaption></figure>"
        )
    out.append("</div>")
    if skipped:
        out.append("<p class='meta'>Not plotted: " + "; ".join(f"{e(k)} ({e(v)})" for k, v in skipped.items()) + "</p>")
    out.append("<h2>Summary</h2><details><summary>every field of the summary</summary><table>")
    out += [f'<tr><td>{e(k)}</td><td class="v">{e(v)}</td></tr>' for k, v in all_rows]
    out.append("</table></details>")
    if scenario_yaml:
        out.append("<h2>Scenario</h2><details><summary>canonical scenario (SI)</summary>")
        out.append(f"<pre>{e(scenario_yaml)}</pre></details>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------
# Entry point
# --------------------------------------------------------------------------------------


def make_report(
    mcap_path: str | Path, out_dir: str | Path | None = None, *, dpi: int = 100, allow_partial: bool = False
) -> Report:
    """Write the PNG figures, ``index.html`` and ``report.json`` for the recording at ``mcap_path``.

    ``out_dir`` defaults to ``report/`` beside the MCAP file.  A damaged recording is refused
    (:class:`edtsim.replay.RecordingDamaged`, naming the damage) unless ``allow_partial``: then
    the usable part is reported, with the damage in a banner and in ``report.json``.
    """
    rec = Recording(mcap_path, allow_partial=allow_partial)
    out = Path(out_dir) if out_dir is not None else rec.path.parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    data = RunData(rec)

    summary = rec.summary()
    source = "recording (summary record)"
    if summary is None:
        try:
            summary = recompute_summary(rec, data)
            source = "recomputed from the recorded samples and scenario"
        except EdtsimError:
            summary, source = {}, "none (no summary and no scenario in the recording)"
    try:
        scenario = rec.scenario_dict()
    except EdtsimError:
        scenario = summary.get("scenario") if isinstance(summary.get("scenario"), Mapping) else None

    category = _category(summary, scenario)
    anode = _anode_model(scenario)
    figures: list[FigureInfo] = []
    skipped: dict[str, str] = {}
    for spec in figure_specs(category, anode):
        panels = spec.panels(data, summary)
        missing = [line.key for panel in panels for line in panel.lines if not data.has(line.key)]
        if missing:
            skipped[spec.name] = "not recorded: " + ", ".join(missing)
            continue
        figures.append(time_history_figure(data, out, spec.name, spec.title, spec.caption, panels, dpi=dpi))
    mass = mass_figure(summary, out, dpi=dpi)
    if mass is not None:
        figures.append(mass)
    else:
        skipped["mass"] = "no mass breakdown in the summary"

    run = summary.get("run") if isinstance(summary.get("run"), Mapping) else {}
    run_rec = rec.run_status()
    status = run.get("status") or run_rec.get("status") or "unknown"
    banner, banner_class = None, ""
    if status == "interrupted":
        at = run.get("interrupted_at_s")
        if at is None and run_rec.get("t_end_ns"):
            at = int(run_rec["t_end_ns"]) / NS_PER_S
        how = "Ctrl-C" if run.get("signal") in (None, "SIGINT") else run["signal"]
        banner = f"The run was interrupted ({how}) at simulated time t = {_fmt(at)} s; figures show the part recorded."
        banner_class = ""
    elif run.get("event"):
        banner = (
            f"The run ended as an event ({run['event']}, status {status}) at simulated time "
            f"t = {_fmt(run.get('event_at_s'))} s; figures show the run up to then."
        )
    elif status == "failed":
        err = run.get("error") or run_rec.get("error") or ""
        banner = f"The run failed: {err if isinstance(err, str) else json.dumps(err)}"
        banner_class = "failed"

    damage = rec.damage_note()
    if damage:
        banner = " ".join(x for x in (f"The recording is damaged; figures show its usable part. {damage}", banner) if x)
        banner_class = "failed"

    sc = scenario or {}
    name = sc.get("name") or rec.edtsim.get("scenario") or rec.path.stem
    meta_rows = [
        ("scenario", f"{name}" + (f" — {sc['description']}" if sc.get("description") else "")),
        ("start (UTC)", str(sc.get("start") or rec.edtsim.get("start", "—"))),
        ("simulated", f"{data.duration_s:g} s = {data.duration_s / 3600:.3g} h, dt = {_fmt(sc.get('dt_s'))} s"),
        ("status", str(status)),
        (
            "transport / master",
            f"{run.get('transport', rec.edtsim.get('transport', '—'))} / "
            f"{run.get('master', rec.edtsim.get('master', '—'))}",
        ),
        ("software", f"edtsim {rec.software_version or '—'}"),
        ("scenario digest", str(summary.get("scenario_digest") or rec.metadata.get("scenario", {}).get("digest", "—"))),
        ("summary", source),
    ]
    scenario_yaml = rec.metadata.get("scenario", {}).get("yaml")
    page = render_html(
        title=f"edtsim run report: {name}",
        meta_rows=meta_rows,
        banner=banner,
        banner_class=banner_class,
        key_rows=key_figure_rows(summary),
        figures=figures,
        skipped=skipped,
        all_rows=flat_rows(summary),
        scenario_yaml=scenario_yaml,
        source=str(rec.path.name),
    )
    html_path = out / INDEX_FILE
    html_path.write_text(page, encoding="utf-8")
    manifest = {
        "recording": str(rec.path),
        "status": status,
        "damage": damage or None,
        "category": category,
        "anode_model": anode,
        "summary_source": source,
        "time_unit": data.time_unit,
        "figures": [asdict(f) for f in figures],
        "skipped": skipped,
    }
    manifest_path = out / MANIFEST_FILE
    manifest_path.write_text(json.dumps(manifest, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return Report(out, html_path, manifest_path, figures, skipped, summary, source)
