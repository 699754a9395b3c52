"""The tether component: declarations, step semantics, state rollback, modes and validity bits."""

from __future__ import annotations

import math

import pytest

from components.constants import E_CHARGE, K_B, M_E
from components.contract import NS_PER_S, Causality, ParameterError, StepError
from components.models import operating as op
from components.models.conductor import Conductor
from components.models.thermal import ThermalEnvironment, ThermalProperties, integrate_temperature
from components.modes import Mode
from components.tether import Tether

DESIGN_INPUTS = {
    "r_eci",
    "v_eci",
    "b_eci",
    "n_e",
    "t_e",
    "j_e_sat",
    "rho_atm",
    "in_eclipse",
    "cos_zenith",
    "earth_view_factor",
    "mode",
    "setpoint_cmd",
    "power_upper_cmd",
    "power_lower_cmd",
    "ion_current_cmd",
    "ion_current_cap_cmd",
    "thrust_cap_cmd",
    "load_resistance_cmd",
}
DESIGN_OUTPUTS = {
    "current",
    "induced_voltage",
    "anode_drop",
    "cathode_drop",
    "impedance",
    "impedance_drop",
    "resistance",
    "temperature",
    "length_actual",
    "load_power",
    "load_voltage",
    "load_resistance",
    "supply_voltage",
    "supply_power",
    "f_em_eci",
    "thrust",
    "force_along_track",
    "efficiency",
    "cloud_radius",
    "bare_collecting_length",
    "ion_current",
    "gas_mass_flow",
    "cathode_gas_mass_flow",
    "anode_current",
    "p_max_available",
    "current_integral",
    "ohmic_heat",
    "model_valid",
    "validity_code",
    "has_operating_point",
}
DT = 10 * NS_PER_S


def run(t: Tether, n: int, dt_ns: int = DT, t0: int = 0) -> None:
    for k in range(n):
        t.step(t0 + k * dt_ns, dt_ns)


def test_declarations_match_design():
    assert set(Tether.input_signals()) == DESIGN_INPUTS
    assert DESIGN_OUTPUTS <= set(Tether.output_signals())
    sources = {s.name: s.source for s in Tether.input_signals().values()}
    assert sources["r_eci"] == "orbit.r_eci" and sources["b_eci"] == "environment.b_eci"
    assert sources["mode"] == "controller.mode" and sources["j_e_sat"] == "environment.j_e_sat"
    params = Tether.parameters()
    for name, flag in (
        ("sigma_en", "N1"),
        ("ionization_fraction", "N8"),
        ("cathode_electron_temperature", "C1"),
        ("thermal_expansion", "M1"),
        ("specific_heat", "T1"),
        ("ion_current_step", "K1"),
        ("impedance_x_min", "Z3"),
    ):
        assert params[name].flag == flag
    assert params["length"].start == 20e3 and params["diameter"].start == 2e-3
    assert all(s.unit is not None and s.description for s in Tether.SIGNALS)
    assert all(s.causality is Causality.OUTPUT for s in Tether.output_signals().values())


def test_initialize_baseline_generator():
    t = Tether()
    t.initialize(0)
    o = t.get_outputs()
    cond = Conductor()
    assert o["temperature"] == 200.0
    assert o["resistance"] == pytest.approx(cond.resistance(200.0), rel=1e-14)
    assert o["length_actual"] == pytest.approx(cond.length(200.0), rel=1e-14)
    r = t.inputs["r_eci"][0]
    v = t.inputs["v_eci"][1]
    assert o["induced_voltage"] == pytest.approx(v * 3e-5 * o["length_actual"], rel=1e-12)
    assert o["load_power"] > 20e3 and o["has_operating_point"] and o["model_valid"]
    assert o["force_along_track"] == pytest.approx(-o["thrust"], rel=1e-12)  # drag
    assert o["thrust"] == pytest.approx(o["current"] * o["length_actual"] * 3e-5, rel=1e-12)
    assert o["ohmic_heat"] == pytest.approx(o["current"] ** 2 * o["resistance"], rel=1e-12)
    assert o["p_max_available"] == pytest.approx(o["load_power"])
    assert o["gas_mass_flow"] > 0 and o["cathode_gas_mass_flow"] > 0
    assert o["tether_mass"] == pytest.approx(169.6, abs=0.05)
    assert r > 6.6e6


def test_rollback_reproduces_a_step_bit_for_bit():
    t = Tether(ionization_fraction=0.5)
    t.set_inputs({"mode": int(Mode.GENERATOR_LIMITED), "power_upper_cmd": 25e3, "power_lower_cmd": 24e3})
    t.initialize(0)
    run(t, 5)
    state = t.get_state()
    t.set_inputs({"in_eclipse": True, "cos_zenith": -0.5, "n_e": 2e11, "j_e_sat": 2e-3})
    t.step(5 * DT, 60 * NS_PER_S)
    first = t.get_outputs()
    first_state = t.get_state()
    t.set_state(state)
    assert t.get_outputs() != first
    t.set_inputs({"in_eclipse": True, "cos_zenith": -0.5, "n_e": 2e11, "j_e_sat": 2e-3})
    t.step(5 * DT, 60 * NS_PER_S)
    assert t.get_outputs() == first
    assert t.get_state() == first_state
    assert t._temperature == first_state["hidden"]["_temperature"]


def test_temperature_step_uses_previous_ohmic_heat():
    t = Tether()
    t.set_inputs({"in_eclipse": True, "cos_zenith": -1.0})
    t.initialize(0)
    o0 = t.get_outputs()
    t.step(0, 60 * NS_PER_S)
    cond = Conductor()
    props = ThermalProperties(mass=cond.mass_single, diameter=2e-3, length=cond.length(200.0))
    r = t.inputs["r_eci"]
    v = t.inputs["v_eci"]
    w = t.params["earth_rotation_rate"]
    v_rel = math.hypot(v[0] + w * r[1], v[1] - w * r[0])
    env = ThermalEnvironment(False, -1.0, t.inputs["earth_view_factor"], 0.0, v_rel)
    q0, r0 = o0["ohmic_heat"], o0["resistance"]
    expected = integrate_temperature(200.0, 60.0, props, env, lambda temp: q0 * cond.resistance(temp) / r0)
    assert t.get_outputs()["temperature"] == pytest.approx(expected, rel=1e-14)
    assert expected > 200.0  # 6 kW of ohmic heat warms the tether even in eclipse


def test_idle_cools_to_equilibrium_in_eclipse():
    t = Tether(initial_temperature=250.0)
    t.set_inputs({"mode": int(Mode.IDLE), "in_eclipse": True, "cos_zenith": -1.0})
    t.initialize(0)
    o = t.get_outputs()
    assert o["current"] == 0.0 and o["thrust"] == 0.0 and o["gas_mass_flow"] == 0.0 and o["ion_current"] == 0.0
    run(t, 300, 60 * NS_PER_S)
    assert t.get_outputs()["temperature"] == pytest.approx(190.0, abs=1.0)


def test_thruster_modes_through_component():
    t = Tether()
    for mode, sp, key in (
        (Mode.THRUSTER_CURRENT, 8.0, "current"),
        (Mode.THRUSTER_VOLTAGE, 6500.0, "supply_voltage"),
        (Mode.THRUSTER_POWER, 40e3, "supply_power"),
        (Mode.THRUSTER_THRUST, 2.0, "thrust"),
    ):
        t.set_inputs({"mode": int(mode), "setpoint_cmd": sp})
        t.initialize(0)
        o = t.get_outputs()
        assert o[key] == pytest.approx(sp, rel=1e-9)
        assert o["force_along_track"] > 0 and o["load_power"] == 0.0 and o["p_max_available"] == 0.0
        assert o["efficiency"] == pytest.approx(o["induced_voltage"] / o["supply_voltage"], rel=1e-12)
    t.set_inputs({"mode": int(Mode.THRUSTER_VOLTAGE), "setpoint_cmd": 1000.0})
    t.step(0, DT)
    o = t.get_outputs()
    assert o["current"] == 0.0 and o["validity_code"] & op.FLAG_THRUSTER_OFF and o["model_valid"]
    assert o["f_em_eci"] == (0.0, 0.0, 0.0)


def test_limited_generator_raises_ion_current():
    t = Tether()
    t.set_inputs(
        {
            "mode": int(Mode.GENERATOR_LIMITED),
            "power_upper_cmd": 40e3,
            "power_lower_cmd": 33e3,
            "ion_current_cap_cmd": 3.0,
        }
    )
    t.initialize(0)
    o = t.get_outputs()
    assert o["ion_current"] > 1.0 and o["validity_code"] & op.FLAG_ION_CURRENT_RAISED
    assert o["load_power"] >= 33e3
    assert o["p_max_available"] < 33e3  # at the commanded 1 A
    assert o["gas_mass_flow"] == pytest.approx(o["ion_current"] * 40 * 1.67262192369e-27 / 1.602176634e-19 / 0.99999)


_J_PER_N = E_CHARGE * math.sqrt(K_B * 1500.0 / (2 * math.pi * M_E))  # J_e∞/n_e, eq. 10e at 1500 K


def _night_bare_contactor(**inputs) -> Tether:
    """Bare + 1 A tip contactor, limited 20/19.5 kW, at n_e = 5e10 m-3 (P_max(1 A) ≈ 14 kW < LL)."""
    t = Tether(anode_model="bare_contactor")
    night = {"n_e": 5e10, "j_e_sat": 5e10 * _J_PER_N, "power_upper_cmd": 20e3, "power_lower_cmd": 19.5e3}
    t.set_inputs({"mode": int(Mode.GENERATOR_LIMITED), **night, **inputs})
    t.initialize(0)
    return t


def test_bare_contactor_limited_raises_ion_current():
    """§14.2 step 3 with a bare + 1 A contactor (FLAGs K1, K2); cap = command fixes I_ia0 (step 5)."""
    o = _night_bare_contactor(ion_current_cap_cmd=2.0).get_outputs()
    fixed = _night_bare_contactor(ion_current_cap_cmd=1.0).get_outputs()
    assert o["p_max_available"] == pytest.approx(fixed["load_power"], rel=1e-12)  # P_max at the commanded 1 A
    assert fixed["ion_current"] == 1.0 and not fixed["validity_code"] & op.FLAG_ION_CURRENT_RAISED
    assert fixed["load_power"] < 19.5e3
    assert 1.0 < o["ion_current"] <= 2.0 and o["validity_code"] & op.FLAG_ION_CURRENT_RAISED
    assert o["load_power"] >= 19.5e3 and o["load_power"] <= 20e3 * (1 + 1e-9)
    # the step below the chosen I_ia0 is not sufficient (smallest sufficient I_ia0, FLAG K2)
    below = _night_bare_contactor(ion_current_cmd=o["ion_current"] - 0.1, ion_current_cap_cmd=o["ion_current"] - 0.1)
    assert below.get_outputs()["p_max_available"] < 19.5e3
    assert o["gas_mass_flow"] == pytest.approx(o["ion_current"] * fixed["gas_mass_flow"], rel=1e-12)  # eq. 25
    assert o["anode_current"] > o["ion_current"] and o["model_valid"]


def test_bare_contactor_limited_ramp_reaches_the_cap():
    """The full ramp 1 → 2 A (11 bare + contactor maxima) ends at the cap when the cap is not enough."""
    t = _night_bare_contactor(n_e=1e10, j_e_sat=1e10 * _J_PER_N, ion_current_cap_cmd=2.0)
    o = t.get_outputs()
    assert o["validity_code"] & op.FLAG_ION_CURRENT_AT_CAP
    assert o["ion_current"] == 2.0 and o["p_max_available"] < 19.5e3


def test_alpha_bar_validity_bit():
    t = Tether(ionization_fraction=0.1, gas_velocity=1.0)
    t.initialize(0)
    o = t.get_outputs()
    assert o["alpha_bar"] == pytest.approx(2.7, rel=3e-3)
    assert o["validity_code"] & op.FLAG_ALPHA_BAR
    assert not o["model_valid"]


def test_no_operating_point_is_not_an_error():
    t = Tether()
    t.set_inputs({"b_eci": (0.0, 3e-5, 0.0)})  # B parallel to v: no EMF
    t.initialize(0)
    o = t.get_outputs()
    assert o["induced_voltage"] == pytest.approx(0.0, abs=1e-9)
    assert not o["has_operating_point"] and o["current"] == 0.0
    assert o["validity_code"] & op.FLAG_NO_OPERATING_POINT and o["model_valid"]


def test_impedance_clamp_bit_at_night_density():
    t = Tether()
    t.set_inputs({"n_e": 2e10, "j_e_sat": 2e-4})
    t.initialize(0)
    o = t.get_outputs()
    assert o["validity_code"] & op.FLAG_IMPEDANCE_CLAMPED and o["model_valid"]


def test_superconducting_and_parallel_tethers():
    sc = Tether(superconducting=True)
    sc.initialize(0)
    o = sc.get_outputs()
    assert o["resistance"] == 0.0 and o["ohmic_heat"] == 0.0 and o["resistive_drop"] == 0.0
    base = Tether()
    base.initialize(0)
    assert o["load_power"] > base.get_outputs()["load_power"]
    four = Tether(n_tethers=4)
    four.initialize(0)
    assert four.get_outputs()["resistance"] == pytest.approx(base.get_outputs()["resistance"] / 4, rel=1e-14)
    assert four.get_outputs()["tether_mass"] == pytest.approx(4 * base.get_outputs()["tether_mass"], rel=1e-14)


def test_corotating_option_lowers_induced_voltage():
    a = Tether()
    b = Tether(velocity_frame="corotating")
    a.initialize(0)
    b.initialize(0)
    assert b.get_outputs()["induced_voltage"] < a.get_outputs()["induced_voltage"]


@pytest.mark.parametrize(
    "anode_model, mode",
    [
        ("bare", Mode.GENERATOR_MAX_POWER),
        ("bare", Mode.GENERATOR_LIMITED),
        ("bare", Mode.BARE_THRUSTER),
        ("bare_contactor", Mode.GENERATOR_MAX_POWER),
    ],
)
def test_bare_models_through_component(anode_model, mode):
    t = Tether(anode_model=anode_model)
    t.set_inputs({"mode": int(mode), "ion_current_cmd": 0.1, "thrust_cap_cmd": 0.0})
    t.initialize(0)
    run(t, 2)
    o = t.get_outputs()
    assert o["has_operating_point"] and o["current"] > 0 and o["model_valid"]
    assert o["thrust"] == pytest.approx(o["current_integral"] * o["b_perp"], rel=1e-12)
    if mode is Mode.BARE_THRUSTER:
        assert o["force_along_track"] > 0 and o["supply_power"] > 0
    else:
        assert o["force_along_track"] < 0 and o["bare_collecting_length"] > 0
    if anode_model == "bare":
        assert o["ion_current"] == 0.0 and o["anode_current"] == 0.0 and o["gas_mass_flow"] == 0.0
    else:
        assert o["ion_current"] == 0.1 and o["anode_current"] > 0.1 and o["cloud_radius"] > 0


@pytest.mark.parametrize(
    "anode_model, mode",
    [("bare", Mode.THRUSTER_POWER), ("contactor", Mode.BARE_THRUSTER), ("bare_contactor", Mode.BARE_THRUSTER)],
)
def test_unsupported_mode_is_a_step_error(anode_model, mode):
    t = Tether(anode_model=anode_model)
    t.set_inputs({"mode": int(mode), "setpoint_cmd": 10.0})
    with pytest.raises(StepError, match="not available"):
        t.initialize(0)


def test_bad_inputs_are_step_errors():
    t = Tether()
    t.set_inputs({"ion_current_cmd": 0.0})
    with pytest.raises(StepError, match="ion_current_cmd"):
        t.initialize(0)
    t = Tether()
    t.set_inputs({"n_e": 0.0})
    with pytest.raises(StepError, match="n_e"):
        t.initialize(0)
    with pytest.raises(StepError, match="cos_zenith"):
        t.set_inputs({"cos_zenith": 2.0})


def test_parameter_errors_name_the_field():
    with pytest.raises(ParameterError) as exc:
        Tether(hollow_inner_diameter=3e-3, bare_length=30e3, length=20e3)
    msg = str(exc.value)
    assert "hollow_inner_diameter" in msg and "bare_length" in msg
    with pytest.raises(ParameterError, match="superconducting"):
        Tether(superconducting=True, anode_model="bare")
    with pytest.raises(ParameterError, match="anode_model"):
        Tether(anode_model="balloon")
    with pytest.raises(ParameterError, match="ionization_fraction"):
        Tether(ionization_fraction=1.5)


# --------------------------------------------------------------------------------------
# Fixed load, fixed temperature / resistance, ion collection (beyond the thesis)
# --------------------------------------------------------------------------------------

FIXED_LOAD = {"mode": int(Mode.GENERATOR_FIXED_LOAD), "load_resistance_cmd": 180.0}


def test_fixed_load_contactor_on_a_constant_condition_step():
    """I = (V_ind − ΔV_A(I) − ΔV_C(I)) / (R_T + Z_I + R_L), held over a step at constant conditions."""
    t = Tether(thermal_model="fixed", fixed_temperature=293.15)
    t.set_inputs(FIXED_LOAD)
    t.initialize(0)
    first = t.get_outputs()
    run(t, 3)
    o = t.get_outputs()
    assert o == first  # constant conditions, fixed temperature: the same point every step
    i = o["current"]
    assert i > o["ion_current"] and o["has_operating_point"]
    drops = o["anode_drop"] + o["cathode_drop"]
    assert i == pytest.approx((o["induced_voltage"] - drops) / (o["resistance"] + o["impedance"] + 180.0), rel=1e-10)
    assert o["load_voltage"] == pytest.approx(i * 180.0, rel=1e-12)
    assert o["load_power"] == pytest.approx(i * i * 180.0, rel=1e-12)
    assert o["efficiency"] == pytest.approx(i * 180.0 / o["induced_voltage"], rel=1e-12)


def test_fixed_load_with_ideal_contact_is_ohms_law():
    """Ideal cathode, no impedance, a 'bare' anode replaced by a contactor at I_ia0 ≈ 0: nearly V/(R_T + R_L)."""
    t = Tether(cathode_model="ideal", impedance_model="fixed", impedance_fixed=0.0, fixed_resistance=70.0)
    t.set_inputs(FIXED_LOAD)
    t.initialize(0)
    o = t.get_outputs()
    assert o["cathode_drop"] == 0.0 and o["impedance_drop"] == 0.0 and o["resistance"] == 70.0
    expected = (o["induced_voltage"] - o["anode_drop"]) / (70.0 + 180.0)
    assert o["current"] == pytest.approx(expected, rel=1e-10)


def test_fixed_load_without_a_resistance_is_a_step_error():
    t = Tether()
    t.set_inputs({"mode": int(Mode.GENERATOR_FIXED_LOAD), "load_resistance_cmd": 0.0})
    with pytest.raises(StepError, match="load_resistance_cmd"):
        t.initialize(0)


@pytest.mark.parametrize("anode_model", ["bare", "bare_contactor"])
def test_fixed_load_bare(anode_model):
    t = Tether(anode_model=anode_model)
    t.set_inputs(FIXED_LOAD)
    t.initialize(0)
    o = t.get_outputs()
    assert o["has_operating_point"] and o["current"] > 0.0
    assert o["load_voltage"] == pytest.approx(o["current"] * 180.0, rel=1e-9)


def test_fixed_temperature_sets_resistance_and_length():
    """R_T = ρ(T) L(T)/A (eq. 85) and L(T) = L0 (1 + α (T − 273.15 K)) at the fixed T; the ODE is off."""
    t_fix = 293.15
    t = Tether(thermal_model="fixed", fixed_temperature=t_fix, initial_temperature=150.0)
    t.set_inputs({"in_eclipse": True, "cos_zenith": -1.0})  # would cool the tether quickly
    t.initialize(0)
    run(t, 5)
    o = t.get_outputs()
    area = math.pi * (2e-3) ** 2 / 4.0
    rho = (-0.1497 + 3.8885e-3 * t_fix + 2.3237e-5 * t_fix**2) * 1e-8
    length = 20e3 * (1.0 + 12.9e-6 * (t_fix - 273.15))
    assert o["temperature"] == t_fix
    assert o["length_actual"] == pytest.approx(length, rel=1e-14)
    assert o["resistance"] == pytest.approx(rho * length / area, rel=1e-12)


def test_fixed_resistance_holds_r_t_and_the_bare_conductivity():
    with pytest.raises(ParameterError, match="fixed_resistance"):
        Tether(superconducting=True, fixed_resistance=10.0)
    fixed = Tether(fixed_resistance=150.0, anode_model="bare")
    fixed.initialize(0)
    run(fixed, 2)
    assert fixed.get_outputs()["resistance"] == 150.0
    # the same R_T from the conductor: same bare operating point
    cond = Conductor()
    natural = Tether(anode_model="bare", thermal_model="fixed", fixed_temperature=200.0)
    natural.initialize(0)
    r_t = cond.resistance(200.0)
    same = Tether(anode_model="bare", thermal_model="fixed", fixed_temperature=200.0, fixed_resistance=r_t)
    same.initialize(0)
    assert same.get_outputs()["current"] == pytest.approx(natural.get_outputs()["current"], rel=1e-12)


def test_ion_collection_changes_the_bare_generator_current_slightly():
    """FLAG B9: the ions change the current by a fraction of order √(m_e/m_i) = 1/171 (O+)."""
    changes = {}
    for label, inputs in (("max", {}), ("fixed", FIXED_LOAD)):
        currents = []
        for kw in ({}, {"ion_collection": True}, {"ion_collection": True, "ion_mass_number": 32.0}):
            t = Tether(anode_model="bare", **kw)
            t.set_inputs(inputs)
            t.initialize(0)
            currents.append(t.get_outputs()["current"])
        i0, i1, i2 = currents
        changes[label] = (abs(i1 / i0 - 1.0), abs(i2 / i0 - 1.0))
    for small, smaller in changes.values():
        assert 1e-4 < small < 0.02 and smaller < small  # a heavier ion (O2+) is collected less
