"""The thesis scenario library (scenarios/thesis/): every file loads, says where it comes from,
states the case its name promises, and a couple of them run (edtsim/scenario.py, runner)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from edtsim.design_point import target_of
from edtsim.fixed_condition import evaluate, load_fixed_condition
from edtsim.runner import run_scenario
from edtsim.scenario import load_scenario
from edtsim.sweep import library_files

REPO = Path(__file__).resolve().parent.parent
LIBRARY = REPO / "scenarios" / "thesis"
FILES = library_files(LIBRARY)
BY_NAME = {p.stem: p for p in FILES}

REQUIRED = [
    "contactor-1A-max",
    "contactor-0.1A-max",
    "bare-max",
    "bare-contactor-1A-max",
    "bare-contactor-0.1A-max",
    "contactor-1A-controlled",
    "bare-controlled",
    "bare-contactor-1A-controlled",
    "bare-contactor-0.1A-controlled",
    "thruster-current-4A",
    "thruster-voltage-5000V",
    "thruster-power-20kW",
    "thruster-thrust-2N",
    *[f"thruster-{m}-mean4N" for m in ("current", "voltage", "power", "thrust")],
    *[f"bare-thruster-L{L}-Lb{lb}" for L in (20, 15) for lb in ("1", "1.5", "2", "2.5")],
    *[f"bare-thruster-L20-Lb{lb}-cap4N" for lb in ("1.5", "2", "2.5", "3", "4", "5")],
    "bare-thruster-L20-Lb3-cap6.25N",
    "mixed-20kW",
    "mixed-25kW",
    "superconducting-contactor-max",
    "inclination-28.5-contactor-max",
    "impedance-1m",
    "impedance-0.5m",
    *[f"impedance-fixed-{z}ohm" for z in (100, 200, 300)],
]


def test_every_required_case_is_in_the_library():
    missing = [n for n in REQUIRED if n not in BY_NAME]
    assert not missing, f"missing scenarios: {missing}"


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_each_file_loads_and_names_its_thesis_source(path):
    sc = load_scenario(path)
    assert sc.name == path.stem
    first = path.read_text(encoding="utf-8").splitlines()[0]
    assert re.match(r"^# Thesis (§\d|Fig)", first), f"first line must name the thesis section/figure: {first!r}"
    assert sc.description.startswith("Thesis §")
    # the thesis baseline around the case: 300 km circular, 16 orbits, April 1980, 20 km x 2 mm
    orbit, tether = sc.params_of("orbit"), sc.params_of("tether")
    assert orbit["initial_altitude"] == 300e3 and orbit["initial_eccentricity"] == 0.0
    assert sc.duration_s == pytest.approx(24.14 * 3600.0)
    assert sc.start == "1980-04-15T00:00:00Z" and sc.dt_s == 10.0
    assert tether["diameter"] == pytest.approx(2e-3, rel=1e-12)
    assert sc.params_of("environment")["sunspot_number"] == 60.0


def _p(name):
    sc = load_scenario(BY_NAME[name])
    return sc, sc.params_of("controller"), sc.params_of("tether")


def test_generator_cases():
    for name, anode, ion in [
        ("contactor-1A-max", "contactor", 1.0),
        ("contactor-0.1A-max", "contactor", 0.1),
        ("bare-max", "bare", None),
        ("bare-contactor-1A-max", "bare_contactor", 1.0),
        ("bare-contactor-0.1A-max", "bare_contactor", 0.1),
    ]:
        _, c, t = _p(name)
        assert c["strategy"] == "max_power" and t["anode_model"] == anode, name
        if ion is not None:
            assert c["ion_current"] == ion, name
    # controlled: UL 20 kW everywhere, LL 19.5 kW where the anode can raise its power (§14.2 item 5)
    for name, lower in [
        ("contactor-1A-controlled", 19.5e3),
        ("bare-controlled", 0.0),
        ("bare-contactor-1A-controlled", 19.5e3),
        ("bare-contactor-0.1A-controlled", 0.0),
    ]:
        _, c, _ = _p(name)
        assert c["strategy"] == "limited" and c["power_upper"] == 20e3 and c["power_lower"] == lower, name
    _, c, t = _p("contactor-1A-controlled")
    assert (c["ion_current"], c["ion_current_cap"], t["ion_current_step"]) == (1.0, 2.0, 0.1)  # FLAG K1
    _, c, t = _p("bare-contactor-1A-controlled")
    assert (c["ion_current"], c["ion_current_cap"], t["ion_current_step"]) == (1.0, 2.0, 0.1)  # FLAG K1
    _, c, _ = _p("bare-contactor-0.1A-controlled")
    assert c["ion_current"] == c["ion_current_cap"] == 0.1  # poor contactor: fixed I_ia0, no ramp (§14.2 item 5)


def test_thruster_cases_and_design_points():
    for name, strategy, setpoint in [
        ("thruster-current-4A", "thruster_current", 4.0),
        ("thruster-voltage-5000V", "thruster_voltage", 5000.0),
        ("thruster-power-20kW", "thruster_power", 20e3),
        ("thruster-thrust-2N", "thruster_thrust", 2.0),
    ]:
        sc, c, t = _p(name)
        assert (c["strategy"], c["setpoint"], t["anode_model"]) == (strategy, setpoint, "contactor"), name
        assert c["ion_current"] == 1.0, name  # the fixed-level cases: I_ia0 = 1 A (model-notes §14.3)
        assert not sc.target
    for mode in ("current", "voltage", "power", "thrust"):
        sc, c, _ = _p(f"thruster-{mode}-mean4N")
        assert c["ion_current"] == 2.0  # §5.7.1: 2 A for the 4-7 A point designs
        tg = target_of(sc)
        assert (c["strategy"], tg.field, tg.value, tg.parameter) == (
            f"thruster_{mode}",
            "thrust.mean_N",
            4.0,
            "controller.setpoint",
        )
    for ul, ll in ((20, 19.5), (25, 24.5)):
        sc, c, _ = _p(f"mixed-{ul}kW")
        tg = target_of(sc)
        assert c["strategy"] == "mixed"
        assert (c["mixed_power_upper"], c["mixed_power_lower"]) == (ul * 1e3, ll * 1e3)
        assert (tg.field, tg.value, tg.parameter) == (
            "semimajor_axis_rate_km_per_day",
            0.0,
            "controller.mixed_thrust_power",
        )


def test_bare_thruster_cases_match_their_names():
    pattern = re.compile(r"^bare-thruster-L(\d+)-Lb([\d.]+)(?:-cap([\d.]+)N)?$")
    seen = 0
    for name in BY_NAME:
        m = pattern.match(name)
        if not m:
            continue
        seen += 1
        _, c, t = _p(name)
        assert c["strategy"] == "bare_thruster" and t["anode_model"] == "bare", name
        assert t["length"] == pytest.approx(float(m.group(1)) * 1e3), name
        assert t["bare_length"] == pytest.approx(float(m.group(2)) * 1e3), name
        assert c["thrust_cap"] == (float(m.group(3)) if m.group(3) else 0.0), name
    assert seen == 15


def test_other_cases():
    _, _, t = _p("superconducting-contactor-max")
    assert t["superconducting"] is True
    sc, _, _ = _p("inclination-28.5-contactor-max")
    assert sc.params_of("orbit")["initial_inclination"] == pytest.approx(math.radians(28.5))
    assert _p("impedance-1m")[2]["impedance_model"] == "fit_1m"
    assert _p("impedance-0.5m")[2]["impedance_model"] == "fit_0_5m"
    for z in (100, 200, 300):
        t = _p(f"impedance-fixed-{z}ohm")[2]
        assert (t["impedance_model"], t["impedance_fixed"]) == ("fixed", float(z))


@pytest.mark.parametrize("path", sorted((LIBRARY / "fixed").glob("*.yaml")), ids=lambda p: p.stem)
def test_fixed_condition_files_load_and_evaluate(path):
    result = evaluate(load_fixed_condition(path))
    assert result["model_valid"] and result["operating_point"]["current"] > 0.0


def test_two_library_cases_run_a_few_steps():
    """Controlled generator and capped bare thruster, 6 steps each with the thesis environment (PyIRI)."""
    sc = load_scenario(BY_NAME["contactor-1A-controlled"], overrides=["duration_s=60", "record=false"])
    res = run_scenario(sc)
    assert res.status.status == "completed" and res.summary["run"]["samples"] == 7
    assert 0.0 < res.summary["power"]["max_load_W"] <= 20e3 * (1 + 1e-9)  # the upper limit holds

    sc = load_scenario(BY_NAME["bare-thruster-L20-Lb5-cap4N"], overrides=["duration_s=60", "record=false"])
    res = run_scenario(sc)
    assert res.status.status == "completed"
    assert 0.0 < res.summary["thrust"]["max_N"] <= 4.0 * (1 + 1e-9)  # the thrust cap holds
    assert res.summary["category"] == "thruster"


def test_validation_scenarios_state_the_tempest_and_tss_settings():
    """scenarios/validation/: the settings docs/validation.md lists, as the issue specifies them."""
    from components.constants import R_EARTH

    for inc in ("1", "28.5"):
        sc = load_scenario(REPO / "scenarios" / "validation" / f"tempest-bare-generator-{inc}deg.yaml")
        o, e, c, t = (sc.params_of(k) for k in ("orbit", "environment", "controller", "tether"))
        assert R_EARTH + o["initial_altitude"] == pytest.approx(6671.2e3, abs=0.5)  # 300 km over 6371.2 km
        assert math.degrees(o["initial_inclination"]) == pytest.approx(float(inc))
        assert (o["frame"], o["zonal_degree"], o["drag_atmosphere"], o["ballistic_coefficient"]) == (
            "inertial",
            0,
            "inertial",
            1136.0,
        )
        assert o["initial_raan"] == o["initial_arg_perigee"] == o["initial_true_anomaly"] == 0.0
        assert sc.start == "1990-04-15T00:00:00Z" and sc.duration_s == 86400.0 and sc.dt_s == 10.0
        assert (e["frame"], e["igrf_epoch"], e["igrf_degree"], e["f107_override"], e["atmosphere_model"]) == (
            "inertial",
            1990.0,
            10,
            110.6,
            "msis",
        )
        assert (c["strategy"], c["load_resistance"]) == ("fixed_load", 180.0)
        assert (t["length"], t["diameter"], t["anode_model"], t["velocity_frame"]) == (20e3, 2e-3, "bare", "corotating")
        assert (t["thermal_model"], t["fixed_temperature"], t["cathode_model"]) == ("fixed", 293.15, "ideal")
    sc = load_scenario(REPO / "scenarios" / "validation" / "tss-1r.yaml")
    o, e, c, t = (sc.params_of(k) for k in ("orbit", "environment", "controller", "tether"))
    assert sc.start == "1996-02-25T00:00:00Z" and c["strategy"] == "idle" and t["length"] == 19.7e3
    assert (e["f107_override"], e["igrf_epoch"], t["velocity_frame"]) == (70.0, 1996.0, "corotating")
    assert math.degrees(o["initial_inclination"]) == pytest.approx(28.5)
