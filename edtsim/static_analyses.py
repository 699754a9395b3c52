"""Tables and plots of the static analyses behind ``edtsim analyze`` (docs/static-analyses.md).

Three analyses, each a function returning a :class:`Table` (printed by the CLI and written
as CSV) and a function writing its PNG figures:

* :func:`deflection_table` / :func:`deflection_plots` — static tether deflection over end
  mass and current (model-notes §8, eqs 86–96, FLAGs D1–D6; thesis Fig. 30), from
  :mod:`components.models.deflection`;
* :func:`cooling_table` / :func:`cooling_plots` — superconducting-tether cooling over flow
  velocity and jacket size (model-notes §10, eqs 104–110, FLAGs S1–S5; thesis Fig. 32), from
  :mod:`components.models.cooling`;
* :func:`power_systems_table` / :func:`power_systems_plots` — solar array + battery and
  solar array + fuel cell/electrolyser sized for the same power (eqs 114–118, FLAGs P1–P4),
  from the helpers of :mod:`edtsim.sizing`, optionally compared with a tether run in
  mixed mode read from its ``summary.json``.

Values are SI inside; the tables carry display units (km, deg, MPa, kW) in their column
headers and CSV keys.  Plots use matplotlib's object API (:class:`matplotlib.figure.Figure`
with the Agg canvas): no pyplot state, no display needed.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from components.models import cooling as cm
from components.models import deflection as dm
from components.models.battery import AG_FE_SPECIFIC_ENERGY, J_PER_WH
from edtsim import sizing as an

# --------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Column:
    """One table column: CSV ``key`` (carries the unit suffix), printed ``label`` and ``unit``, number format."""

    key: str
    label: str
    unit: str = ""
    fmt: str = ".4g"

    def text(self, value: Any) -> str:
        if value is None:
            return "—"
        if isinstance(value, str):
            return value
        v = float(value)
        return format(v, self.fmt) if math.isfinite(v) else str(v)


@dataclass
class Table:
    """A titled table: columns, rows (dicts keyed by ``Column.key``) and notes printed above it."""

    title: str
    columns: list[Column]
    rows: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def column(self, key: str) -> list[Any]:
        """The values of one column."""
        return [r.get(key) for r in self.rows]

    def format(self) -> str:
        """Aligned text: title, notes, a label line, a unit line and one line per row.

        Text columns are left-aligned, numbers right-aligned; two spaces between columns.
        """
        cells = [[c.text(r.get(c.key)) for c in self.columns] for r in self.rows]
        labels = [c.label for c in self.columns]
        units = [f"[{c.unit}]" if c.unit else "" for c in self.columns]
        widths = [max([len(labels[i]), len(units[i])] + [len(row[i]) for row in cells]) for i in range(len(labels))]
        text_col = [all(isinstance(r.get(c.key), str) for r in self.rows) and bool(self.rows) for c in self.columns]

        def line(items: Sequence[str]) -> str:
            parts = [s.ljust(w) if t else s.rjust(w) for s, w, t in zip(items, widths, text_col)]
            return "  ".join(parts).rstrip()

        out = [self.title]
        out += [f"  {n}" for n in self.notes]
        out += ["", line(labels), line(units)]
        out += [line(row) for row in cells]
        return "\n".join(out)

    def write_csv(self, path: str | Path) -> Path:
        """Write the rows as CSV (header: the column keys; full float precision)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow([c.key for c in self.columns])
            for r in self.rows:
                vals = r.get
                w.writerow(["" if vals(c.key) is None else vals(c.key) for c in self.columns])
        return path


def _figure(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (7.0, 5.0)):
    from matplotlib.figure import Figure  # lazy: optional heavy dependency (plots only)

    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, format="png")
    return path


# --------------------------------------------------------------------------------------
# Deflection (model-notes §8, thesis §2.5.4, §5.4, Fig. 30)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DeflectionSetup:
    """Common inputs of the deflection study (SI; defaults: thesis Fig. 30a, model-notes §8).

    ``omega2`` None → μ/r³ at ``altitude``.  ``bare_length`` is measured from the tip
    (the insulated length of eq. 93 is L − bare_length, FLAG B4); 0 = fully insulated
    (uniform load), L = fully bare (quadratic load).  ``force_per_amp`` is B⊥ (FLAG D6).
    """

    length: float = 20.0e3
    tether_mass: float = 175.0
    altitude: float = 300.0e3
    omega2: float | None = None
    bare_length: float = 0.0
    force_per_amp: float = dm.F_EM_PER_AMP

    @property
    def omega_squared(self) -> float:
        return dm.orbital_rate_squared(self.altitude) if self.omega2 is None else float(self.omega2)

    def deflection(self, end_mass: float, current: float) -> dm.Deflection:
        """The closed-form :class:`~components.models.deflection.Deflection` for one end mass and current."""
        if not (math.isfinite(self.bare_length) and 0.0 <= self.bare_length <= self.length):
            raise an.AnalysisError(f"bare_length = {self.bare_length!r} m: must be in [0, L = {self.length:g}] m")
        tether = dm.StaticTether(self.length, self.tether_mass, end_mass, self.omega_squared)
        return dm.Deflection(tether, current * self.force_per_amp, self.length - self.bare_length)


DEFLECTION_COLUMNS = [
    Column("end_mass_kg", "end mass", "kg", ".1f"),
    Column("current_A", "current", "A", ".3g"),
    Column("force_N_per_m", "f at base", "N/m", ".4g"),
    Column("tip_deflection_km", "tip deflection", "km", ".4f"),
    Column("base_angle_deg", "base angle", "deg", ".3f"),
    Column("tip_per_base_angle_m_per_deg", "tip/base angle", "m/deg", ".2f"),
    Column("rigid_angle_deg", "rigid angle eq 87", "deg", ".3f"),
    Column("base_tension_N", "tension T(0)", "N", ".4g"),
    Column("numeric_tip_deflection_km", "tip, numerical", "km", ".4f"),
    Column("closed_minus_numeric_m", "closed - numerical", "m", ".1e"),
]


def deflection_table(
    end_masses: Sequence[float], currents: Sequence[float], setup: DeflectionSetup | None = None
) -> Table:
    """Tip deflection, base angle, eq. 87's rigid estimate and the numerical cross-check for every (m_E, I)."""
    setup = DeflectionSetup() if setup is None else setup
    o2 = setup.omega_squared
    lb = setup.length - setup.bare_length
    load = (
        "uniform (fully insulated)"
        if setup.bare_length == 0.0
        else (
            "fully bare, quadratic (eq. 93b)"
            if lb == 0.0
            else f"insulated {lb:g} m + bare {setup.bare_length:g} m (eqs 93a,b)"
        )
    )
    table = Table(
        "Static tether deflection (eqs 86-96, FLAGs D1-D6)",
        DEFLECTION_COLUMNS,
        notes=[
            f"L = {setup.length:g} m, M_t = {setup.tether_mass:g} kg, Omega^2 = {o2:.5g} 1/s^2"
            + (f" ({setup.altitude / 1e3:g} km circular)" if setup.omega2 is None else ""),
            f"load: {load}; f = I x {setup.force_per_amp:g} N/(m A) (FLAG D6)",
        ],
    )
    for m_e in end_masses:
        for cur in currents:
            d = setup.deflection(m_e, cur)
            num = d.numerical()
            tip = d.tip_deflection
            table.rows.append(
                {
                    "end_mass_kg": float(m_e),
                    "current_A": float(cur),
                    "force_N_per_m": d.force,
                    "tip_deflection_km": tip / 1e3,
                    "base_angle_deg": math.degrees(d.base_angle),
                    "tip_per_base_angle_m_per_deg": d.tip_over_base_angle if d.base_angle else None,
                    "rigid_angle_deg": math.degrees(dm.rigid_angle(d.force, m_e, o2)),
                    "base_tension_N": d.tether.beta,
                    "numeric_tip_deflection_km": num.tip_deflection / 1e3,
                    "closed_minus_numeric_m": tip - num.tip_deflection,
                }
            )
    return table


def deflection_plots(
    out_dir: str | Path,
    end_masses: Sequence[float],
    currents: Sequence[float],
    setup: DeflectionSetup | None = None,
    n_points: int = 201,
) -> list[Path]:
    """Deflection shapes like thesis Fig. 30: (a) over end mass at the first current, (b) over current at the
    first end mass.

    Writes ``deflection_shapes.png`` (the two panels) and ``deflection_tip_vs_end_mass.png``
    (tip deflection and base angle against end mass for every current).
    """
    setup = DeflectionSetup() if setup is None else setup
    out = Path(out_dir)
    y = np.linspace(0.0, setup.length, n_points)
    fig, ax = _figure(1, 2, (11.0, 5.0))
    i0, m0 = currents[0], end_masses[0]
    for m_e in end_masses:
        d = setup.deflection(m_e, i0)
        ax[0, 0].plot(np.asarray(d.w(y)) / 1e3, y / 1e3, label=f"m_E = {m_e:g} kg")
    for cur in currents:
        d = setup.deflection(m0, cur)
        ax[0, 1].plot(np.asarray(d.w(y)) / 1e3, y / 1e3, label=f"I = {cur:g} A")
    ax[0, 0].set_title(f"(a) I = {i0:g} A")
    ax[0, 1].set_title(f"(b) m_E = {m0:g} kg")
    for a in ax[0]:
        a.set_xlabel("deflection w [km]")
        a.set_ylabel("distance along tether y [km]")
        a.grid(True, alpha=0.3)
        a.legend()
    bare = f", bare length {setup.bare_length:g} m" if setup.bare_length else ", fully insulated"
    fig.suptitle(f"Static deflection, L = {setup.length / 1e3:g} km, M_t = {setup.tether_mass:g} kg{bare}")
    paths = [_save(fig, out / "deflection_shapes.png")]

    masses = np.linspace(min(end_masses) * 0.5, max(end_masses) * 1.5, 60)
    fig, ax = _figure(1, 2, (11.0, 4.5))
    for cur in currents:
        tips, angles = [], []
        for m_e in masses:
            d = setup.deflection(m_e, cur)
            tips.append(d.tip_deflection / 1e3)
            angles.append(math.degrees(d.base_angle))
        ax[0, 0].plot(masses, tips, label=f"I = {cur:g} A")
        ax[0, 1].plot(masses, angles, label=f"I = {cur:g} A")
    ax[0, 0].set_ylabel("tip deflection [km]")
    ax[0, 1].set_ylabel("base angle [deg]")
    for a in ax[0]:
        a.set_xlabel("end mass m_E [kg]")
        a.grid(True, alpha=0.3)
        a.legend()
    paths.append(_save(fig, out / "deflection_tip_vs_end_mass.png"))
    return paths


# --------------------------------------------------------------------------------------
# Superconducting-tether cooling (model-notes §10, thesis §2.5.6, §5.5, Fig. 32)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CoolingSetup:
    """Common inputs of the cooling study (SI; defaults: the thesis's 1 mm wire, 1 mm wall, 20 km, LN2 at 77 K).

    ``heat_flux`` (W/m² of outer surface) None → :func:`~components.models.cooling.worst_case_heat_flux`
    at ``altitude``; ``background_temp`` (K) overrides it.  ``omega2`` None → μ/r³ at ``altitude``.
    """

    wire_radius: float = 1.0e-3
    thickness: float = 1.0e-3
    length: float = 20.0e3
    inlet_temperature: float = 77.0
    altitude: float = 300.0e3
    omega2: float | None = None
    heat_flux: float | None = None
    background_temp: float | None = None
    coolant: cm.Coolant = cm.LN2
    pump_efficiency: float = cm.PUMP_EFFICIENCY
    prandtl_exponent: float = cm.PRANDTL_EXPONENT

    @property
    def omega_squared(self) -> float:
        return dm.orbital_rate_squared(self.altitude) if self.omega2 is None else float(self.omega2)

    @property
    def flux(self) -> float:
        return cm.worst_case_heat_flux(self.altitude) if self.heat_flux is None else float(self.heat_flux)

    def jacket(self, inner_radius: float) -> cm.CoolingJacket:
        return cm.CoolingJacket(self.wire_radius, inner_radius, self.thickness, self.length)

    def analyse(self, velocity: float, inner_radius: float) -> cm.CoolingResult:
        return cm.cooling_analysis(
            velocity,
            self.jacket(inner_radius),
            coolant=self.coolant,
            inlet_temperature=self.inlet_temperature,
            omega2=self.omega_squared,
            heat_flux=self.flux if self.background_temp is None else None,
            background_temp=self.background_temp,
            pump_efficiency=self.pump_efficiency,
            prandtl_exponent=self.prandtl_exponent,
        )

    def min_velocity(self, inner_radius: float) -> float:
        """Lowest velocity of the turbulent friction law (Re_D = 3000), m/s."""
        return cm.MIN_REYNOLDS * self.coolant.kinematic_viscosity / self.jacket(inner_radius).hydraulic_diameter


COOLING_COLUMNS = [
    Column("jacket_inner_radius_mm", "R_i", "mm", ".3g"),
    Column("velocity_m_per_s", "U", "m/s", ".3g"),
    Column("reynolds", "Re_D", "", ".0f"),
    Column("friction_coefficient", "C_f", "", ".4g"),
    Column("outlet_temperature_K", "T_out", "K", ".2f"),
    Column("pressure_drop_friction_MPa", "dp friction", "MPa", ".4g"),
    Column("pressure_drop_gravity_MPa", "dp gravity", "MPa", ".4g"),
    Column("pressure_drop_MPa", "dp net", "MPa", ".4g"),
    Column("mass_flow_kg_per_s", "m_dot", "kg/s", ".4f"),
    Column("mass_flow_kg_per_day", "m_dot", "kg/day", ".0f"),
    Column("pump_power_kW", "P_pump", "kW", ".4g"),
    Column("hoop_stress_MPa", "hoop stress", "MPa", ".4g"),
]


def cooling_table(
    velocities: Sequence[float], jacket_radii: Sequence[float], setup: CoolingSetup | None = None
) -> Table:
    """Outlet temperature, pressure drops, mass flow, pump power and hoop stress for every (R_i, U)."""
    setup = CoolingSetup() if setup is None else setup
    c = setup.coolant
    first = setup.analyse(velocities[0], jacket_radii[0])
    flux_src = (
        f"T_BK = {setup.background_temp:g} K given"
        if setup.background_temp is not None
        else (
            f"q_in = {first.heat_flux:.4g} W/m^2"
            + (" (worst case, eqs 99-101)" if setup.heat_flux is None else " (given)")
            + f" -> T_BK = {first.background_temperature:.4g} K (eq. 104d)"
        )
    )
    table = Table(
        "Superconducting tether cooling (eqs 104-110, FLAGs S1-S5)",
        COOLING_COLUMNS,
        notes=[
            f"coolant {c.name}: rho = {c.density:g} kg/m^3, mu = {c.viscosity:g} Pa s, Pr = {c.prandtl:g}, "
            f"C_p = {c.specific_heat:g} J/(kg K) (FLAG S3)",
            f"T_i = {setup.inlet_temperature:g} K, R_w = {setup.wire_radius * 1e3:g} mm, "
            f"t = {setup.thickness * 1e3:g} mm, L = {setup.length:g} m, Omega^2 = {setup.omega_squared:.5g} 1/s^2, "
            f"eta_pump = {setup.pump_efficiency:g}",
            flux_src,
            "dp net = friction - gravity gradient (eq. 109) = pump pressure; hoop stress = dp R_i/t (FLAG S4)",
        ],
    )
    for r_i in jacket_radii:
        for u in velocities:
            r = setup.analyse(u, r_i)
            table.rows.append(
                {
                    "jacket_inner_radius_mm": r_i * 1e3,
                    "velocity_m_per_s": float(u),
                    "reynolds": r.reynolds,
                    "friction_coefficient": r.friction_coefficient,
                    "outlet_temperature_K": r.outlet_temperature,
                    "pressure_drop_friction_MPa": r.pressure_drop_friction / 1e6,
                    "pressure_drop_gravity_MPa": r.pressure_drop_gravity / 1e6,
                    "pressure_drop_MPa": r.pressure_drop / 1e6,
                    "mass_flow_kg_per_s": r.mass_flow,
                    "mass_flow_kg_per_day": r.mass_flow_per_day,
                    "pump_power_kW": r.pump_power / 1e3,
                    "hoop_stress_MPa": r.hoop_stress / 1e6,
                }
            )
    return table


def cooling_plots(
    out_dir: str | Path,
    velocities: Sequence[float],
    jacket_radii: Sequence[float],
    setup: CoolingSetup | None = None,
    n_points: int = 120,
) -> list[Path]:
    """Curves like thesis Fig. 32 over flow velocity, one per jacket radius.

    Writes ``cooling_outlet_temperature.png``, ``cooling_pressure_drop.png``,
    ``cooling_pump_power.png`` and ``cooling_temperature_profile.png`` (T along the tether at
    each listed velocity, first jacket radius).  The velocity axis spans half the smallest to
    1.25 × the largest listed velocity, starting no lower than Re_D = 3000.
    """
    setup = CoolingSetup() if setup is None else setup
    out = Path(out_dir)
    u_lo, u_hi = 0.5 * min(velocities), 1.25 * max(velocities)
    curves: dict[float, tuple[np.ndarray, list[cm.CoolingResult]]] = {}
    for r_i in jacket_radii:
        lo = max(u_lo, 1.001 * setup.min_velocity(r_i))
        us = np.linspace(lo, max(u_hi, 1.01 * lo), n_points)
        curves[r_i] = (us, [setup.analyse(float(u), r_i) for u in us])

    def plot(fname: str, getter: Callable[[cm.CoolingResult], float], ylabel: str, logy: bool, hline=None) -> Path:
        fig, ax = _figure(1, 1, (7.0, 5.0))
        a = ax[0, 0]
        for r_i, (us, res) in curves.items():
            a.plot(us, [getter(r) for r in res], label=f"R_i = {r_i * 1e3:g} mm")
        if hline is not None:
            a.axhline(hline[0], color="k", ls="--", lw=0.8, label=hline[1])
        if logy:
            a.set_yscale("log")
        a.set_xlabel("coolant velocity U [m/s]")
        a.set_ylabel(ylabel)
        a.grid(True, alpha=0.3, which="both")
        a.legend()
        a.set_title(
            f"{setup.coolant.name}, T_i = {setup.inlet_temperature:g} K, L = {setup.length / 1e3:g} km, "
            f"R_w = {setup.wire_radius * 1e3:g} mm"
        )
        return _save(fig, out / fname)

    paths = [
        plot(
            "cooling_outlet_temperature.png",
            lambda r: r.outlet_temperature,
            "outlet temperature T_out [K]",
            False,
            (cm.NITROGEN_CRITICAL_TEMPERATURE, "N2 critical point 126.1 K"),
        ),
        plot("cooling_pressure_drop.png", lambda r: r.pressure_drop / 1e6, "pressure drop (eq. 109) [MPa]", True),
        plot("cooling_pump_power.png", lambda r: r.pump_power / 1e3, "pump power (eq. 110) [kW]", True),
    ]
    fig, ax = _figure(1, 1, (7.0, 5.0))
    a = ax[0, 0]
    xi = np.linspace(0.0, 1.0, 81)
    r_i = jacket_radii[0]
    for u in velocities:
        res = setup.analyse(u, r_i)
        a.plot(xi * setup.length / 1e3, res.temperature_profile(xi), label=f"U = {u:g} m/s")
    a.set_xlabel("distance from the inlet x [km]")
    a.set_ylabel("coolant temperature [K]")
    a.set_title(f"Temperature along the tether, R_i = {r_i * 1e3:g} mm")
    a.grid(True, alpha=0.3)
    a.legend()
    paths.append(_save(fig, out / "cooling_temperature_profile.png"))
    return paths


# --------------------------------------------------------------------------------------
# Power systems (model-notes §11.3, thesis §2.7, §5.8)
# --------------------------------------------------------------------------------------


POWER_COLUMNS = [
    Column("system", "system", ""),
    Column("power_kW", "power", "kW", ".4g"),
    Column("solar_array_power_eol_kW", "P_SA(EOL)", "kW", ".4g"),
    Column("solar_array_area_m2", "A_SA", "m^2", ".4g"),
    Column("solar_array_kg", "solar array", "kg", ".1f"),
    Column("regulator_kg", "regulator", "kg", ".1f"),
    Column("storage_kg", "storage", "kg", ".1f"),
    Column("tether_hardware_kg", "tether hw", "kg", ".1f"),
    Column("total_kg", "total", "kg", ".1f"),
    Column("specific_power_W_per_kg", "specific power", "W/kg", ".2f"),
    Column("mass_vs_tether", "mass / tether", "", ".3f"),
]

#: Summary fields read by :func:`tether_from_summary` (docs/analysis.md).
SUMMARY_FIELDS = (
    "category",
    "mass.total_kg",
    "mass.solar_array_kg",
    "mass.regulator_kg",
    "mass.battery_kg",
    "mixed.load_power_W",
    "mixed.thrust_power_W",
    "power.delivered_W",
)


def _get(doc: Mapping[str, Any], dotted: str) -> Any:
    cur: Any = doc
    for part in dotted.split("."):
        if not isinstance(cur, Mapping) or part not in cur:
            return None
        cur = cur[part]
    return cur


def load_summary(path: str | Path) -> dict[str, Any]:
    """Read a run's ``summary.json``; :class:`~edtsim.analysis.AnalysisError` if it is missing or not JSON."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise an.AnalysisError(f"--summary {p}: no such file (give the summary.json of an 'edtsim run')") from exc
    except (OSError, ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError, too deep
        raise an.AnalysisError(f"--summary {p}: cannot read it as UTF-8 JSON: {exc}") from exc
    if not isinstance(doc, dict):
        raise an.AnalysisError(f"--summary {p}: must be a JSON object (an 'edtsim run' summary.json)")
    return doc


def tether_from_summary(summary: Mapping[str, Any], source: str = "summary") -> dict[str, Any]:
    """The tether system of a run: delivered (load) power and mass breakdown.

    The load power is ``mixed.load_power_W`` (mixed mode) or else ``power.delivered_W``; the
    masses are ``mass.total_kg``, ``mass.solar_array_kg``, ``mass.regulator_kg`` and
    ``mass.battery_kg`` (docs/analysis.md).  Raises AnalysisError naming a missing field.
    """
    power = _get(summary, "mixed.load_power_W")
    power_key = "mixed.load_power_W"
    if power is None:
        power, power_key = _get(summary, "power.delivered_W"), "power.delivered_W"
    total = _get(summary, "mass.total_kg")
    problems = []
    if not isinstance(power, (int, float)) or not power > 0.0:
        problems.append(
            f"mixed.load_power_W / power.delivered_W = {power!r}: must be a power > 0 W "
            "(a generator or mixed-mode run; thruster runs deliver no load power)"
        )
    if not isinstance(total, (int, float)) or not total > 0.0:
        problems.append(f"mass.total_kg = {total!r}: must be a mass > 0 kg")
    if problems:
        raise an.AnalysisError(f"{source}: " + "; ".join(problems))
    sa = _get(summary, "mass.solar_array_kg") or 0.0
    reg = _get(summary, "mass.regulator_kg") or 0.0
    batt = _get(summary, "mass.battery_kg") or 0.0
    return {
        "category": _get(summary, "category"),
        "power_W": float(power),
        "power_field": power_key,
        "thrust_power_W": _get(summary, "mixed.thrust_power_W"),
        "solar_array_kg": float(sa),
        "regulator_kg": float(reg),
        "battery_kg": float(batt),
        "total_kg": float(total),
        "solar_array_power_W": _get(summary, "mixed.solar_array_power_W"),
    }


def _system_rows(
    power: float, tether_total: float | None, eta_cr_battery: float, eta_cr_fce: float
) -> list[dict[str, Any]]:
    both = an.power_system_comparison(power, eta_cr_battery=eta_cr_battery, eta_cr_fce=eta_cr_fce)
    rows = []
    for name, label, storage_keys in (
        ("solar_battery", "SA + battery", ("battery_kg",)),
        ("solar_fuel_cell", "SA + FCE", ("fuel_cell_kg", "electrolyzer_kg", "reactant_and_tankage_kg")),
    ):
        r = both[name]
        p_eol = r["solar_array_power_eol_W"]
        total = r["total_kg"]
        rows.append(
            {
                "system": label,
                "power_kW": power / 1e3,
                "solar_array_power_eol_kW": p_eol / 1e3,
                "solar_array_area_m2": an.solar_array_area(an.solar_array_power_bol(p_eol)),
                "solar_array_kg": r["solar_array_kg"],
                "regulator_kg": r["regulator_kg"],
                "storage_kg": sum(r[k] for k in storage_keys),
                "tether_hardware_kg": None,
                "total_kg": total,
                "specific_power_W_per_kg": power / total,
                "mass_vs_tether": total / tether_total if tether_total else None,
            }
        )
    return rows


def power_systems_table(
    powers: Sequence[float],
    summary: Mapping[str, Any] | None = None,
    summary_source: str = "summary",
    eta_cr_battery: float = an.ETA_CR_BATTERY,
    eta_cr_fce: float = an.ETA_CR_FCE,
) -> Table:
    """Solar array + battery and solar array + FCE masses for each continuous power (W), eqs 114–118.

    With ``summary`` (an ``edtsim run`` summary.json document) the tether system is added and
    both alternatives are also sized for its delivered power, with their mass ratio to it.
    """
    table = Table(
        "Power systems sized for the same continuous power (eqs 114-118, FLAGs P1-P4)",
        POWER_COLUMNS,
        notes=[
            f"t_SH = {an.T_SHADOW / 60:g} min, t_s = {an.T_SUN / 60:g} min, eta_P = {an.ETA_P:g}, "
            f"eta_CR = {eta_cr_battery:g} (battery) / {eta_cr_fce:g} (FCE, FLAG P4)",
            f"SA {an.SOLAR_ARRAY_SPECIFIC_POWER:.2f} W/kg of P_SA(EOL) (FLAG P3), regulator "
            f"{an.REGULATOR_KG_PER_KW:g} kg/kW x P_SA(EOL), battery {AG_FE_SPECIFIC_ENERGY / J_PER_WH:g} Wh/kg"
            " x P t_SH",
            f"FCE: fuel cell {an.FUEL_CELL_KG_PER_KW:g} kg/kW, electrolyser {an.ELECTROLYZER_KG_PER_KW:g} kg/kW of "
            f"charging power, reactants {an.fuel_cell_kg_per_kw_day():.2f} kg/(kW day) x t_SH"
            f" x {1 + an.TANKAGE_RATIO:g} (eq. 118)",
            f"A_SA from eqs 116-117 with eta_s = {an.ETA_SOLAR_CELL:g}, phi_D = {an.SOLAR_DEGRADATION:g}",
        ],
    )
    tether = None
    if summary is not None:
        tether = tether_from_summary(summary, summary_source)
        p = tether["power_W"]
        sa_power = tether["solar_array_power_W"]
        hw = tether["total_kg"] - tether["solar_array_kg"] - tether["regulator_kg"] - tether["battery_kg"]
        table.rows.append(
            {
                "system": f"tether ({tether['category'] or 'run'})",
                "power_kW": p / 1e3,
                "solar_array_power_eol_kW": sa_power / 1e3 if isinstance(sa_power, (int, float)) else None,
                "solar_array_area_m2": None,
                "solar_array_kg": tether["solar_array_kg"],
                "regulator_kg": tether["regulator_kg"],
                "storage_kg": tether["battery_kg"],
                "tether_hardware_kg": hw,
                "total_kg": tether["total_kg"],
                "specific_power_W_per_kg": p / tether["total_kg"],
                "mass_vs_tether": 1.0,
            }
        )
        table.rows += _system_rows(p, tether["total_kg"], eta_cr_battery, eta_cr_fce)
        thr = tether["thrust_power_W"]
        table.notes.append(
            f"tether from {summary_source}: load power {p / 1e3:.4g} kW ({tether['power_field']})"
            + (f", thrust power {thr / 1e3:.4g} kW" if isinstance(thr, (int, float)) else "")
            + "; tether hw = tether + contactors + misc"
        )
    for p in powers:
        table.rows += _system_rows(float(p), None, eta_cr_battery, eta_cr_fce)
    return table


def power_systems_plots(
    out_dir: str | Path,
    powers: Sequence[float],
    summary: Mapping[str, Any] | None = None,
    summary_source: str = "summary",
    eta_cr_battery: float = an.ETA_CR_BATTERY,
    eta_cr_fce: float = an.ETA_CR_FCE,
) -> list[Path]:
    """``power_systems_mass.png``: (a) total mass against power for both systems (and the tether run),
    (b) mass breakdown at each listed power."""
    out = Path(out_dir)
    tether = tether_from_summary(summary, summary_source) if summary is not None else None
    pts = list(powers) + ([tether["power_W"]] if tether else [])
    grid = np.linspace(0.25 * min(pts), 1.25 * max(pts), 100)
    fig, ax = _figure(1, 2, (12.0, 5.0))
    a = ax[0, 0]
    totals = [_system_rows(float(p), None, eta_cr_battery, eta_cr_fce) for p in grid]
    a.plot(grid / 1e3, [t[0]["total_kg"] for t in totals], label="SA + battery")
    a.plot(grid / 1e3, [t[1]["total_kg"] for t in totals], label="SA + FCE")
    if tether:
        a.plot([tether["power_W"] / 1e3], [tether["total_kg"]], "k*", ms=12, label=f"tether ({tether['category']})")
    a.set_xlabel("continuous power [kW]")
    a.set_ylabel("system mass [kg]")
    a.set_title("(a) total mass")
    a.grid(True, alpha=0.3)
    a.legend()

    b = ax[0, 1]
    labels, parts = [], {"solar array": [], "regulator": [], "storage": []}
    for p in powers:
        for row in _system_rows(float(p), None, eta_cr_battery, eta_cr_fce):
            labels.append(f"{row['system']}\n{p / 1e3:g} kW")
            parts["solar array"].append(row["solar_array_kg"])
            parts["regulator"].append(row["regulator_kg"])
            parts["storage"].append(row["storage_kg"])
    x = np.arange(len(labels))
    bottom = np.zeros(len(labels))
    for name, vals in parts.items():
        b.bar(x, vals, bottom=bottom, label=name)
        bottom += np.asarray(vals)
    b.set_xticks(x, labels, fontsize=8)
    b.set_ylabel("mass [kg]")
    b.set_title("(b) breakdown")
    b.legend()
    return [_save(fig, out / "power_systems_mass.png")]
