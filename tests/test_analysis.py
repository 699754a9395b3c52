"""Systems analysis (model-notes §11, §14.4, §15 step 3): hand-computed series and the thesis's figures."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from components.constants import G0
from components.modes import Mode
from components.registry import component_classes
from edtsim import sizing as an
from edtsim.analysis import NEEDS, AnalysisError, SummaryAccumulator

GEN = int(Mode.GENERATOR_MAX_POWER)
LIM = int(Mode.GENERATOR_LIMITED)
THR_P = int(Mode.THRUSTER_POWER)
THR_V = int(Mode.THRUSTER_VOLTAGE)

BASE_TETHER = {"length0": 20e3, "diameter": 2e-3, "n_tethers": 1}
#: every output of the five components: what a full run records
ALL = tuple(f"{name}.{sig}" for name, cls in component_classes().items() for sig in cls.output_signals())


def feed(acc: SummaryAccumulator, times, rows) -> dict:
    for t, row in zip(times, rows):
        acc.add(t, row)
    s = acc.summary()
    json.dumps(s, allow_nan=False)  # JSON-serialisable, no NaN/inf
    return s


# --- the thesis's figures -------------------------------------------------------------


def test_tether_mass_2mm_20km_is_169_6_kg():
    assert an.tether_mass(20e3, 2e-3) == pytest.approx(169.6, abs=0.05)  # model-notes §7
    assert an.tether_mass(20e3, 2e-3, n_tethers=3) == pytest.approx(3 * 169.646, rel=1e-4)
    hollow = an.tether_mass(20e3, 2e-3, hollow_inner_diameter=1e-3)
    assert hollow == pytest.approx(169.646 * 0.75, rel=1e-4)
    with pytest.raises(AnalysisError, match="hollow_inner_diameter"):
        an.tether_mass(20e3, 2e-3, hollow_inner_diameter=3e-3)


def test_argon_anode_gas_13_1_kg_per_amp_year():
    """eq. 25: m_i/(e f) per ion ampere; argon (μ = 40, m_i = μ m_p), f = 1 → 13.1–13.2 kg/(A·yr)."""
    assert an.anode_gas_kg_per_amp_year() == pytest.approx(13.1, abs=0.1)
    assert an.anode_gas_kg_per_amp_year(40.0, 0.5) == pytest.approx(2 * an.anode_gas_kg_per_amp_year(), rel=1e-12)
    with pytest.raises(AnalysisError, match="ionization_fraction"):
        an.anode_gas_kg_per_amp_year(40.0, 1.5)


def test_cathode_gas_022_kg_per_amp_year():
    """eq. 84 (FLAG C2): 0.035 √M; argon 0.22 kg/(A·yr)."""
    assert an.cathode_gas_kg_per_amp_year() == pytest.approx(0.22, abs=0.005)


def test_fuel_cell_9_7_kg_per_kw_day_from_eq_118():
    """eq. 118 with ΔG = 228 kJ/mol, 0.018 kg/mol (FLAG P2), V_oc/V = 1/0.7 → 'about 9.7 kg/kW/day'."""
    assert an.fuel_cell_kg_per_kw_day() == pytest.approx(9.7, rel=0.005)
    assert an.fuel_cell_kg_per_kw_day() == pytest.approx(1000 / 228000 * 0.018 / 0.7 * 86400, rel=1e-12)


def test_solar_array_specific_power_40_98():
    assert an.SOLAR_ARRAY_SPECIFIC_POWER == pytest.approx(40.98, abs=0.005)  # FLAG P3: 12.5 kW / 305 kg


def test_breakeven_and_drag_fuel_formulas():
    # §5.3.2: t_BE = M/(9.7 P_D[kW] − ṁ_R)
    assert an.breakeven_days(1000.0, 20e3, 50.0) == pytest.approx(1000.0 / (9.7 * 20 - 50))
    assert an.breakeven_days(1000.0, 5e3, 60.0) is None  # 48.5 − 60 < 0: never breaks even
    # eq. 138: 1 N at Isp 450 s
    assert an.drag_makeup_fuel_kg_per_day(1.0) == pytest.approx(86400 / (G0 * 450.0))
    assert an.drag_makeup_fuel_kg_per_day(1.0) == pytest.approx(19.58, abs=0.01)


def test_regulator_and_contactor_masses():
    assert an.regulator_mass(20e3) == pytest.approx(120.0)  # 6 kg/kW (E3)
    assert an.contactor_mass(10.0, 1.5, 13.0) == pytest.approx(50.0 + 19.5)


# --- eq. 137 on hand-computed series ----------------------------------------------------


def test_constant_power_no_battery_and_p_d_097_p():
    acc = SummaryAccumulator({"controller": {"strategy": "max_power"}, "tether": BASE_TETHER}, 10.0, signals=ALL)
    rows = [{"tether.load_power": 20e3, "controller.mode": GEN, "orbit.orbital_period": 100.0}] * 31
    s = feed(acc, [10.0 * k for k in range(31)], rows)
    assert s["power"]["delivered_W"] == pytest.approx(0.97 * 20e3)
    assert s["battery"]["energy_deficit_J"] == pytest.approx(0.0, abs=1e-6)
    assert s["battery"]["capacity_Wh"] == pytest.approx(0.0, abs=1e-9)
    assert s["mass"]["battery_kg"] == pytest.approx(0.0, abs=1e-9)
    assert s["run"]["duration_s"] == 300.0 and s["run"]["steps"] == 30 and s["run"]["orbits"] == pytest.approx(3.0)


def square_wave_rows(**extra):
    # trapezoid weights 5, 10, 10, 10, 5 s: 30 kW carries 20 s, 10 kW carries 20 s → <P> = 20 kW
    return [
        {"tether.load_power": p, "controller.mode": GEN, "orbit.orbital_period": 20.0, **extra}
        for p in (30e3, 30e3, 10e3, 10e3, 30e3)
    ]


def test_square_wave_exact_deficit_and_e2_capacity():
    acc = SummaryAccumulator({"controller": {"strategy": "max_power"}, "tether": BASE_TETHER}, 10.0, signals=ALL)
    s = feed(acc, [0.0, 10.0, 20.0, 30.0, 40.0], square_wave_rows())
    assert s["power"]["mean_load_W"] == pytest.approx(20e3)
    assert s["power"]["delivered_W"] == pytest.approx(19.4e3)
    # E_DEFICIT = Σ w (20 − P)^+ = (10 + 10) s × 10 kW = 200 kJ = E_EXCESS (eq. 137)
    assert s["battery"]["energy_deficit_J"] == pytest.approx(2e5)
    assert s["battery"]["energy_excess_J"] == pytest.approx(2e5)
    # FLAG E2: per-orbit deficit, 40 s run / 20 s period = 2 orbits → 100 kJ = 27.78 Wh → 0.556 kg
    assert s["battery"]["capacity_J"] == pytest.approx(1e5)
    assert s["battery"]["capacity_Wh"] == pytest.approx(1e5 / 3600)
    assert s["mass"]["battery_kg"] == pytest.approx(1e5 / (50 * 3600))
    assert s["power"]["max_load_W"] == 30e3 and s["power"]["min_load_W"] == 10e3


def test_square_wave_eta_b_variant():
    """FLAG E1 variant: η_b E_EXCESS = E_DEFICIT → 0.9 (30 − X) = X − 10, X = 37/1.9 kW."""
    params = {"controller": {"strategy": "max_power"}, "analysis": {"battery_model": "eta_b"}, "tether": BASE_TETHER}
    s = feed(SummaryAccumulator(params, 10.0, signals=ALL), [0.0, 10.0, 20.0, 30.0, 40.0], square_wave_rows())
    x = 37e3 / 1.9
    assert s["battery"]["model"] == "eta_b"
    assert s["power"]["delivered_W"] == pytest.approx(0.97 * x, rel=1e-9)
    assert s["battery"]["energy_deficit_J"] == pytest.approx(20.0 * (x - 10e3), rel=1e-9)
    assert 0.9 * s["battery"]["energy_excess_J"] == pytest.approx(s["battery"]["energy_deficit_J"], rel=1e-9)
    # the power component's parameter is used when the analysis block does not override it
    params = {"controller": {"strategy": "max_power"}, "power": {"battery_model": "eta_b"}, "tether": BASE_TETHER}
    s2 = feed(SummaryAccumulator(params, 10.0, signals=ALL), [0.0, 10.0, 20.0, 30.0, 40.0], square_wave_rows())
    assert s2["power"]["delivered_W"] == pytest.approx(s["power"]["delivered_W"])


def test_uneven_sample_times_use_trapezoid_weights():
    acc = SummaryAccumulator({"controller": {"strategy": "max_power"}}, 10.0, signals=ALL)
    rows = [{"tether.load_power": p, "controller.mode": GEN} for p in (0.0, 10e3, 10e3)]
    s = feed(acc, [0.0, 10.0, 30.0], rows)
    # ∫P dt = 5·10 + (5 + 10)·10 + 10·10 = 250 kJ... as weights: 5·0 + 15·10e3 + 10·10e3
    assert s["power"]["mean_load_W"] == pytest.approx(250e3 / 30.0)


def test_leveled_power_helper_matches_a_brute_force_root():
    rng = np.random.default_rng(3)
    p = rng.uniform(5e3, 40e3, 400)
    w = rng.uniform(1.0, 20.0, 400)
    p_d, e_ex, e_def = an.leveled_power(p, w, 0.97, "eta_b", 0.9)
    xs = np.linspace(5e3, 40e3, 350001)
    f = [0.9 * np.dot(w, np.maximum(p - x, 0)) - np.dot(w, np.maximum(x - p, 0)) for x in xs[::1000]]
    i = int(np.argmin(np.abs(f)))
    assert p_d / 0.97 == pytest.approx(xs[::1000][i], abs=100.0)
    assert 0.9 * e_ex == pytest.approx(e_def, rel=1e-9)


_LEVELED_IN_A_CHILD = """
import json, sys
import numpy as np
from edtsim import sizing
rng = np.random.default_rng(11)
p = rng.uniform(5e3, 40e3, 60000)
w = rng.uniform(1.0, 20.0, 60000)
out = [sizing.leveled_power(p, w, 0.97, model, 0.9) for model in ("literal", "eta_b")]
print(json.dumps([[x.hex() for x in r] for r in out]))
"""


def test_leveled_power_is_the_same_bits_whatever_the_blas_threads():
    """eq. 137's sums over a long series are correctly rounded (math.fsum): the same bits whatever
    the process's BLAS threading (a BLAS dot gave a 3-day sweep point other last bits on a Dask
    worker), and the correctly rounded sum of the products."""
    results = set()
    for threads in ("1", "2", "4"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads}
        out = subprocess.run([sys.executable, "-c", _LEVELED_IN_A_CHILD], env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        results.add(out.stdout.strip())
    assert len(results) == 1
    (literal, eta_b), = [json.loads(r) for r in results]
    rng = np.random.default_rng(11)
    p = rng.uniform(5e3, 40e3, 60000)
    w = rng.uniform(1.0, 20.0, 60000)
    x = math.fsum((w * p).tolist()) / math.fsum(w.tolist())  # the literal level, summed exactly here
    assert float.fromhex(literal[0]) == 0.97 * x
    assert float.fromhex(literal[1]) == math.fsum((w * np.maximum(p - x, 0.0)).tolist())
    assert float.fromhex(eta_b[2]) > 0.0


# --- masses and figures of merit on a synthetic generator run -----------------------------


def generator_rows(n=11):
    rows = []
    for k in range(n):
        p = 20e3 + 10e3 * math.sin(2 * math.pi * k / 10)
        rows.append(
            {
                "tether.load_power": p,
                "tether.current": 5.0 + k * 0.5,
                "tether.ion_current": 1.0 if k < 5 else 2.0,
                "tether.induced_voltage": 4000.0 + k,
                "tether.efficiency": 0.6,
                "tether.thrust": 0.3,
                "controller.mode": LIM,
                "orbit.along_track_force": -0.3,
                "orbit.orbital_period": 50.0,
                "orbit.semimajor_axis": 6678e3 - 2.0 * k,
                "orbit.eccentricity": 1e-4 * k,
                "orbit.inclination": math.radians(1.0),
                "orbit.raan": (math.radians(350.0) + 0.05 * k) % (2 * math.pi),
                "orbit.arg_perigee": 0.0,
                "power.state_of_charge": 0.5 - 0.01 * k,
            }
        )
    return rows


def test_generator_masses_follow_section_11_2():
    params = {"controller": {"strategy": "limited"}, "tether": BASE_TETHER, "power": {}}
    times = [10.0 * k for k in range(11)]
    s = feed(SummaryAccumulator(params, 10.0, signals=ALL), times, generator_rows())
    m = s["mass"]
    max_i = 10.0
    mean_i = np.dot(an_weights(times), [5.0 + k * 0.5 for k in range(11)]) / 100.0
    mean_ion = np.dot(an_weights(times), [1.0] * 5 + [2.0] * 6) / 100.0
    assert s["current"]["max_A"] == max_i and s["current"]["mean_A"] == pytest.approx(mean_i)
    assert s["ion_current"]["mean_A"] == pytest.approx(mean_ion)
    assert m["tether_kg"] == pytest.approx(169.646, rel=1e-4)
    # the tether's declared default f = 0.99999 (FLAG N8) applies when the parameter is not given
    gas_rate = an.anode_gas_kg_per_amp_year(40.0, 0.99999)
    assert m["anode_contactor_kg"] == pytest.approx(5 * max_i + gas_rate * mean_ion)
    assert m["cathode_kg"] == pytest.approx(5 * max_i + 0.035 * math.sqrt(40) * mean_i)
    assert m["regulator_kg"] == pytest.approx(6.0 * s["power"]["max_load_W"] / 1000)  # E3: max P(t)
    assert m["misc_kg"] == 100.0 and m["solar_array_kg"] is None
    parts = ("tether_kg", "regulator_kg", "battery_kg", "anode_contactor_kg", "cathode_kg", "misc_kg")
    assert m["total_kg"] == pytest.approx(sum(m[k] for k in parts))
    assert s["specific_power_W_per_kg"] == pytest.approx(s["power"]["delivered_W"] / m["total_kg"])
    assert s["specific_mass_kg_per_kW"] == pytest.approx(1000.0 / s["specific_power_W_per_kg"])
    # eq. 138 with F̄_drag = −mean(orbit.along_track_force) = 0.3 N
    fuel = 0.3 / (G0 * 450.0) * 86400
    assert s["drag"]["mean_drag_N"] == pytest.approx(0.3)
    assert s["drag_makeup_fuel_kg_per_day"] == pytest.approx(fuel)
    assert s["breakeven_days"] == pytest.approx(m["total_kg"] / (9.7 * s["power"]["delivered_W"] / 1e3 - fuel))
    # orbit: a falls 2 m per 10 s = 17.28 km/day; RAAN unwraps across 360°
    assert s["semimajor_axis_rate_km_per_day"] == pytest.approx(-2.0 / 10.0 * 86400 / 1e3)
    assert s["orbit"]["semimajor_axis_change_km"] == pytest.approx(-0.020)
    assert s["orbit"]["raan_change_deg"] == pytest.approx(math.degrees(0.5))
    assert s["orbit"]["eccentricity_change"] == pytest.approx(1e-3)
    assert s["orbit"]["inclination_change_deg"] == pytest.approx(0.0, abs=1e-12)
    assert s["battery"]["simulated_min_state_of_charge"] == pytest.approx(0.4)
    # thruster and mixed fields do not apply
    assert s["thrust"]["mean_N"] is None and s["supply_power"]["mean_W"] is None
    assert s["mass_per_thrust_kg_per_N"] is None and s["thruster_efficiency"] is None and s["mixed"] is None
    assert s["efficiency"]["mean"] == pytest.approx(0.6)


def an_weights(times):
    t = np.asarray(times)
    w = np.zeros(t.size)
    w[:-1] += 0.5 * np.diff(t)
    w[1:] += 0.5 * np.diff(t)
    return w


def test_pure_bare_tether_has_no_anode_contactor():
    rows = generator_rows()
    for r in rows:
        r["tether.ion_current"] = 0.0
    times = [10.0 * k for k in range(11)]
    s = feed(SummaryAccumulator({"tether": dict(BASE_TETHER, anode_model="bare")}, 10.0, signals=ALL), times, rows)
    assert s["mass"]["anode_contactor_kg"] == 0.0
    assert s["ion_current"]["mean_A"] is None and s["gas"]["anode_kg"] is None
    assert s["mass"]["cathode_kg"] > 50.0
    # B2: a bare tether with a tip contactor sizes the contactor by the max total current
    s2 = feed(
        SummaryAccumulator({"tether": dict(BASE_TETHER, anode_model="bare_contactor")}, 10.0, signals=ALL), times, rows
    )
    assert s2["mass"]["anode_contactor_kg"] == pytest.approx(5.0 * 10.0)
    # the analysis override wins over the tether parameter
    s3 = feed(
        SummaryAccumulator(
            {"tether": dict(BASE_TETHER, anode_model="contactor"), "analysis": {"anode": "bare"}}, 10.0, signals=ALL
        ),
        times,
        rows,
    )
    assert s3["mass"]["anode_contactor_kg"] == 0.0
    with pytest.raises(AnalysisError, match="anode"):
        feed(SummaryAccumulator({"analysis": {"anode": "plasma"}}, 10.0, signals=ALL), times, rows)


def test_cathode_gas_model_follows_the_tether_parameter():
    rows = generator_rows()
    times = [10.0 * k for k in range(11)]
    s = feed(
        SummaryAccumulator({"tether": dict(BASE_TETHER, cathode_mass_flow_model="acoustic")}, 10.0, signals=ALL),
        times,
        rows,
    )
    assert s["gas"]["cathode_kg_per_A_yr"] == pytest.approx(0.0077 * math.sqrt(40), rel=0.01)  # FLAG C2


# --- thruster and mixed runs ----------------------------------------------------------


def test_thruster_voltage_figures_of_merit_and_null_generator_fields():
    params = {"controller": {"strategy": "thruster_voltage", "setpoint": 6000.0}, "tether": BASE_TETHER}
    times = [0.0, 10.0, 20.0, 30.0, 40.0]
    thrust = [0.0, 0.5, 0.5, 0.0, 0.5]  # off when the EMF is too high (constant V)
    supply = [0.0, 10e3, 10e3, 0.0, 10e3]
    rows = [
        {
            "controller.mode": THR_V,
            "tether.thrust": f,
            "tether.supply_power": ps,
            "tether.current": -f * 4.0,
            "tether.ion_current": 1.0,
            "tether.efficiency": 0.8 if f else 0.0,
            "tether.force_along_track": 0.45 if f else 0.0,
            "orbit.speed": 7700.0,
            "orbit.orbital_period": 40.0,
        }
        for f, ps in zip(thrust, supply)
    ]
    s = feed(SummaryAccumulator(params, 10.0, signals=ALL), times, rows)
    w = an_weights(times)
    f_mean = float(np.dot(w, thrust) / 40.0)
    p_mean = float(np.dot(w, supply) / 40.0)
    assert s["thrust"]["mean_N"] == pytest.approx(f_mean)
    assert s["thrust"]["mean_while_thrusting_N"] == pytest.approx(0.5)
    assert s["thrust"]["thrusting_fraction"] == pytest.approx(25.0 / 40.0)
    assert s["supply_power"]["max_W"] == 10e3
    m = s["mass"]
    assert m["regulator_kg"] == pytest.approx(60.0)  # E3: 6 kg/kW × max supply power
    assert m["battery_kg"] is None and m["solar_array_kg"] is None  # E4: power source excluded
    assert m["total_kg"] == pytest.approx(
        m["tether_kg"] + m["regulator_kg"] + m["anode_contactor_kg"] + m["cathode_kg"] + 100.0
    )
    assert s["mass_per_thrust_kg_per_N"] == pytest.approx(m["total_kg"] / f_mean)
    assert s["power_per_thrust_W_per_N"] == pytest.approx(p_mean / f_mean)
    assert s["mass_per_thrust_while_thrusting_kg_per_N"] == pytest.approx(m["total_kg"] / 0.5)
    assert s["power_per_thrust_while_thrusting_W_per_N"] == pytest.approx(10e3 / 0.5)
    assert s["thruster_efficiency"] == pytest.approx(0.8)
    assert s["thruster_energy_efficiency"] == pytest.approx(0.45 * 7700.0 / 10e3)
    for key in ("specific_power_W_per_kg", "drag_makeup_fuel_kg_per_day", "breakeven_days"):
        assert s[key] is None
    assert s["power"]["mean_load_W"] is None and s["power"]["delivered_W"] is None
    assert s["battery"]["capacity_Wh"] is None and s["battery"]["model"] is None


def test_mixed_mode_solar_array_and_eq_139_balance():
    """§14.4 / P3: SA = (P_thr + P_load)/0.97/40.98; eq. 139 residual from the along-track work."""
    params = {"controller": {"strategy": "mixed", "mixed_thrust_power": 12e3}, "tether": BASE_TETHER}
    times = [10.0 * k for k in range(8)]
    rows = []
    for k in range(8):
        night = k < 4
        rows.append(
            {
                "controller.mode": LIM if night else THR_P,
                "environment.in_eclipse": night,
                "tether.load_power": 20e3 if night else 0.0,
                "tether.supply_power": 0.0 if night else 12e3,
                "tether.thrust": 0.0 if night else 0.6,
                "tether.current": 6.0 if night else -3.0,
                "tether.ion_current": 1.0,
                "orbit.along_track_force": -0.5 if night else 0.5,
                "orbit.speed": 7700.0,
                "orbit.orbital_period": 70.0,
            }
        )
    s = feed(SummaryAccumulator(params, 10.0, signals=ALL), times, rows)
    assert s["power"]["delivered_W"] == pytest.approx(0.97 * 20e3)
    assert s["mixed"]["thrust_power_W"] == pytest.approx(12e3)
    assert s["mass"]["solar_array_kg"] == pytest.approx((12e3 + 0.97 * 20e3) / 0.97 / (12.5e3 / 305))
    assert s["thrust"]["mean_N"] == pytest.approx(0.6)
    # night samples carry 5+10+10+5 s... weights: k=0: 5, k=1..3: 10, k=4..6: 10, k=7: 5 → night 35 s, day 35 s
    assert s["mixed"]["night_drag_work_J"] == pytest.approx(0.5 * 7700 * 35.0)
    assert s["mixed"]["day_thrust_work_J"] == pytest.approx(0.5 * 7700 * 35.0)
    assert s["mixed"]["eq139_residual_J"] == pytest.approx(0.0, abs=1e-6)
    assert s["mass"]["battery_kg"] == pytest.approx(0.0, abs=1e-9)  # constant night power
    assert s["mass"]["total_kg"] is not None and s["specific_power_W_per_kg"] is not None
    assert s["breakeven_days"] is None and s["drag_makeup_fuel_kg_per_day"] is None
    assert s["mass_per_thrust_kg_per_N"] is None
    # regulator: the tether circuit's power, max(generator peak without an UL given, thrust supply), not P_SA(EOL)
    assert s["power"]["regulator_peak_W"] == pytest.approx(20e3)
    parts = ("tether_kg", "regulator_kg", "battery_kg", "anode_contactor_kg", "cathode_kg", "misc_kg", "solar_array_kg")
    assert s["mass"]["total_kg"] == pytest.approx(sum(s["mass"][k] for k in parts))
    assert s["mass"]["regulator_kg"] == pytest.approx(6.0 * 20.0)  # 6 kg/kW (FLAG E3)
    # with the upper limit given, the regulator is sized on it (here above the thrust supply power)
    limited = dict(params, controller={**params["controller"], "mixed_power_upper": 25e3})
    s2 = feed(SummaryAccumulator(limited, 10.0, signals=ALL), times, rows)
    assert s2["power"]["regulator_peak_W"] == pytest.approx(25e3)
    big_thrust = dict(params, controller={**params["controller"], "mixed_power_upper": 5e3})
    assert feed(SummaryAccumulator(big_thrust, 10.0, signals=ALL), times, rows)["power"][
        "regulator_peak_W"
    ] == pytest.approx(12e3)


def _orbit_rows(e0: float, omega_rate: float) -> tuple[list[float], list[dict]]:
    times = [600.0 * k for k in range(50)]
    rows = [
        {"orbit.eccentricity": e0, "orbit.arg_perigee": (0.3 + omega_rate * t) % (2 * math.pi), "orbit.raan": 0.0}
        for t in times
    ]
    return times, rows


def test_perigee_rate_is_fitted_or_null_with_the_reason():
    rate = math.radians(16.96) / 86400.0  # J2 at 300 km, 1°
    times, rows = _orbit_rows(2e-3, rate)
    o = feed(SummaryAccumulator({"controller": {"strategy": "idle"}}, 600.0, signals=ALL), times, rows)["orbit"]
    assert o["arg_perigee_rate_deg_per_day"] == pytest.approx(16.96, rel=1e-9)  # through the 2π wrap
    assert o["arg_perigee_rate_note"] is None
    times, rows = _orbit_rows(2e-3, rate)
    rows[0] = dict(rows[0], **{"orbit.eccentricity": 0.0})  # starts circular: ω undefined there
    o = feed(SummaryAccumulator({"controller": {"strategy": "idle"}}, 600.0, signals=ALL), times, rows)["orbit"]
    assert o["arg_perigee_rate_deg_per_day"] is None and "not defined" in o["arg_perigee_rate_note"]
    assert o["raan_rate_deg_per_day"] == 0.0


def test_idle_run_has_no_system_figures():
    rows = [{"controller.mode": int(Mode.IDLE), "tether.current": 0.0, "orbit.semimajor_axis": 6.678e6}] * 3
    s = feed(SummaryAccumulator({"controller": {"strategy": "idle"}}, 10.0, signals=ALL), [0.0, 10.0, 20.0], rows)
    assert s["category"] == "idle"
    for key in ("regulator_kg", "battery_kg", "anode_contactor_kg", "cathode_kg", "total_kg"):
        assert s["mass"][key] is None
    assert s["mass"]["tether_kg"] == pytest.approx(169.646, rel=1e-4)
    assert s["efficiency"]["mean"] is None and s["power"]["delivered_W"] is None


def test_summary_lists_assumptions_and_single_sample_run():
    acc = SummaryAccumulator({}, 10.0, signals=ALL)
    s = feed(acc, [0.0], [{"tether.load_power": 5e3, "controller.mode": GEN}])
    assert s["run"]["duration_s"] == 0.0 and s["run"]["steps"] == 0 and s["run"]["orbits"] is None
    assert s["power"]["mean_load_W"] == 5e3 and s["power"]["delivered_W"] == pytest.approx(0.97 * 5e3)
    assert "declared default" in s["assumptions"]["length"]
    assert s["mass"]["tether_kg"] == pytest.approx(169.646, rel=1e-4)


@pytest.mark.parametrize(
    "params, dt, match",
    [
        ({"analysis": {"bogus": 1}}, 10.0, "bogus"),
        ({"controller": {"strategy": "warp"}}, 10.0, "strategy"),
        ({"analysis": {"battery_model": "ideal"}}, 10.0, "battery_model"),
        ({}, 0.0, "dt_s"),
    ],
)
def test_bad_arguments_raise_analysis_errors(params, dt, match):
    with pytest.raises(AnalysisError, match=match):
        SummaryAccumulator(params, dt, signals=ALL)


def test_every_needed_signal_is_an_output_of_the_components():
    """The table of needed signals names real outputs (a renamed output must be renamed there too)."""
    for need in NEEDS:
        assert all(sig in ALL for sig in need.signals), need


@pytest.mark.parametrize(
    "strategy, dropped, field",
    [
        ("max_power", "tether.load_power", "power.mean_load_W"),
        ("thruster_current", "tether.thrust", "thrust.mean_N"),
        ("thruster_current", "tether.force_along_track", "thruster_energy_efficiency"),
        ("idle", "orbit.eccentricity", "orbit.eccentricity_change"),
        ("mixed", "orbit.speed", "mixed.eq139_residual_J"),
    ],
)
def test_a_missing_signal_is_an_error_when_the_accumulator_is_built(strategy, dropped, field):
    signals = [s for s in ALL if s != dropped]
    with pytest.raises(AnalysisError) as info:
        SummaryAccumulator({"controller": {"strategy": strategy}}, 10.0, signals=signals)
    assert f"summary field {field} needs the signal {dropped}" in str(info.value)


def test_missing_signals_are_all_listed_and_alternatives_accepted():
    signals = [s for s in ALL if s not in ("orbit.orbital_period", "orbit.semimajor_axis", "tether.current")]
    with pytest.raises(AnalysisError) as info:
        SummaryAccumulator({}, 10.0, signals=signals)
    text = str(info.value)
    assert "run.orbital_period_s needs the signal orbit.orbital_period or orbit.semimajor_axis" in text
    assert "current.mean_A needs the signal tether.current" in text
    assert "semimajor_axis_rate_km_per_day" in text
    # an analysis override replaces the period signal; the drag has two alternatives
    signals = [s for s in ALL if s not in ("orbit.orbital_period", "orbit.along_track_force")]
    SummaryAccumulator({"analysis": {"orbital_period": 5400.0}}, 10.0, signals=signals)
    # a signal a category does not use may be missing (a generator has no thrust field)
    SummaryAccumulator(
        {"controller": {"strategy": "max_power"}}, 10.0, signals=[s for s in ALL if s != "tether.thrust"]
    )


def test_times_must_increase():
    acc = SummaryAccumulator({}, 10.0, signals=ALL)
    acc.add(0.0, {})
    with pytest.raises(AnalysisError, match="t_s"):
        acc.add(0.0, {})


# --- static power-system comparison (eqs 114–118, FLAGs P1–P4) ----------------------------------


def test_eqs_114_to_117():
    # eq. 114 (P1): 20 kW for 35 min at η_CR = 0.9 → 12.96 kWh
    assert an.storage_charge_energy(20e3) / 3.6e6 == pytest.approx(20 * 35 / 60 / 0.9)
    # eq. 115: P_SA(EOL) = [P_THR + E (60/t_s)]/η_P
    e = an.storage_charge_energy(20e3)
    assert an.solar_array_power_eol(20e3, e) == pytest.approx((20e3 + e / (55 * 60)) / 0.97)
    # eq. 116/117: BOL power and area
    assert an.solar_array_power_bol(1000.0, 0.15, 0.03) == pytest.approx(1000.0 / 0.15 / 0.97)
    assert an.solar_array_area(1353.0) == pytest.approx(1.0)


def test_solar_battery_system_mass_p3():
    p = 20e3
    p_sa = (p + (p * 35 / 60 / 0.9) * (60 / 55)) / 0.97
    expected = p_sa / (12.5e3 / 305) + p * (35 / 60) / 50.0 + 6.0 * p_sa / 1000
    r = an.solar_battery_system_mass(p)
    assert r["solar_array_power_eol_W"] == pytest.approx(p_sa)
    assert r["total_kg"] == pytest.approx(expected)


def test_solar_fuel_cell_system_mass_p4():
    p = 20e3
    p_ch = p * (35 / 55) / 0.69
    p_sa = (p + p_ch) / 0.97
    react = 1000 / 228000 * 0.018 / 0.7 * (p / 1000) * 35 * 60
    expected = p_sa / (12.5e3 / 305) + 6 * p_sa / 1000 + 10 * 20 + 9 * p_ch / 1000 + 1.15 * react
    r = an.solar_fuel_cell_system_mass(p)
    assert r["charging_power_W"] == pytest.approx(p_ch)
    assert r["total_kg"] == pytest.approx(expected)
    both = an.power_system_comparison(p)
    assert both["solar_fuel_cell"]["total_kg"] == pytest.approx(expected)
    assert both["solar_battery"]["total_kg"] == pytest.approx(an.solar_battery_system_mass(p)["total_kg"])
    with pytest.raises(AnalysisError, match="unknown"):
        an.power_system_comparison(p, eta=0.5)


def test_mixed_mode_solar_array_helper():
    assert an.mixed_mode_solar_array_mass(10e3, 19.4e3) == pytest.approx(29.4e3 / 0.97 / 40.9836, rel=1e-4)
