"""Power component: regulator + Ag-Fe battery (thesis §2.7, eq. 137; FLAGs E1, E4)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from components.contract import NS_PER_S, ParameterError
from components.models.battery import AG_FE_SPECIFIC_ENERGY, battery_step, leveled_regulator_input
from components.modes import Mode
from components.power import Power

DT = 10 * NS_PER_S  # 10 s macro step
GEN = int(Mode.GENERATOR_MAX_POWER)
LIM = int(Mode.GENERATOR_LIMITED)
THR = int(Mode.THRUSTER_POWER)
IDLE = int(Mode.IDLE)


def run(power: Power, series, t0_inputs=None, dt_ns: int = DT):
    """Initialise with t0_inputs (or the first element), then step through ``series`` of input dicts."""
    first = t0_inputs if t0_inputs is not None else series[0]
    power.set_inputs(first)
    power.initialize(0)
    outs = [power.get_outputs()]
    for k, inputs in enumerate(series):
        power.set_inputs(inputs)
        power.step(k * dt_ns, dt_ns)
        outs.append(power.get_outputs())
    return outs


def balance(o: dict, e0: float) -> float:
    """in − (out + losses + stored) of the cumulative outputs, J."""
    inflow = o["load_energy"] + o["external_energy"]
    outflow = (
        o["delivered_energy"]
        + o["supply_energy"]
        + o["regulator_loss_energy"]
        + o["battery_loss_energy"]
        + o["energy_spilled"]
        + (o["battery_energy"] - e0)
    )
    return inflow - outflow


def test_defaults_are_the_thesis_figures():
    p = Power()
    assert p.params["regulator_efficiency"] == 0.97
    assert p.params["battery_efficiency"] == 0.9
    assert p.params["battery_specific_energy"] == pytest.approx(50 * 3600)
    assert p.params["battery_model"] == "literal"
    assert p.get_outputs()["state_of_charge"] == 0.5


def test_constant_load_levels_to_097_P_and_battery_idle():
    """Constant P: P_D = η_reg P (eq. 137), no battery flow, SoC constant."""
    p = Power()
    outs = run(p, [{"load_power": 25e3, "mode": GEN}] * 50)
    for o in outs:
        assert o["bus_power"] == pytest.approx(0.97 * 25e3, rel=1e-12)
        assert o["battery_power"] == pytest.approx(0.0, abs=1e-6)
        assert o["state_of_charge"] == pytest.approx(0.5, abs=1e-12)
        assert o["regulator_loss"] == pytest.approx(0.03 * 25e3, rel=1e-9)
    last = outs[-1]
    assert last["load_energy"] == pytest.approx(25e3 * 500.0)
    assert last["delivered_energy"] == pytest.approx(0.97 * 25e3 * 500.0)
    assert last["energy_excess"] == pytest.approx(0.0, abs=1e-3)
    assert last["energy_deficit"] == pytest.approx(0.0, abs=1e-3)


def test_fixed_delivered_power_square_wave_exact_battery():
    """P_D fixed: a 30/10 kW square wave around X = 20 kW charges and discharges 10 kW × 10 s per step."""
    p = Power(delivered_power=0.97 * 20e3, battery_capacity=1e7, initial_state_of_charge=0.5)
    series = [{"load_power": 30e3 if k % 2 == 0 else 10e3, "mode": GEN} for k in range(20)]
    outs = run(p, series, t0_inputs={"load_power": 20e3, "mode": GEN})
    for k, o in enumerate(outs[1:]):
        expected = 5e6 + (1e5 if k % 2 == 0 else 0.0)
        assert o["battery_energy"] == pytest.approx(expected, abs=1e-6)
        assert o["battery_power"] == pytest.approx(1e4 if k % 2 == 0 else -1e4)
        assert o["bus_power"] == pytest.approx(0.97 * 20e3)
    assert outs[-1]["energy_excess"] == pytest.approx(10 * 1e5)
    assert outs[-1]["energy_deficit"] == pytest.approx(10 * 1e5)


def test_online_leveling_uses_running_mean():
    """Online P_D = η_reg × running time mean (eq. 137): after 30, 10 kW the mean is 20 kW."""
    p = Power()
    outs = run(p, [{"load_power": 30e3, "mode": GEN}, {"load_power": 10e3, "mode": GEN}])
    assert outs[1]["leveled_power"] == pytest.approx(0.97 * 30e3)
    assert outs[2]["leveled_power"] == pytest.approx(0.97 * 20e3)
    assert outs[2]["battery_power"] == pytest.approx(-10e3)
    assert outs[2]["regulator_demand"] == pytest.approx(20e3)


def test_full_battery_spills_and_empty_battery_leaves_load_unserved():
    cap = 1.0e5  # 100 kJ
    p = Power(delivered_power=0.97 * 20e3, battery_capacity=cap, initial_state_of_charge=0.9)
    # charge at 10 kW for 10 s: 1e5 J offered, 1e4 J room → full after 1 s, 9e4 J spilled
    outs = run(p, [{"load_power": 30e3, "mode": GEN}], t0_inputs={"load_power": 20e3, "mode": GEN})
    o = outs[-1]
    assert o["state_of_charge"] == 1.0
    assert o["energy_spilled"] == pytest.approx(9e4)
    assert o["spilled_power"] == pytest.approx(1e4)
    assert o["battery_power"] == 0.0
    assert o["bus_power"] == pytest.approx(0.97 * 20e3)
    # now discharge at 15 kW: 1e5 J lasts 6.667 s of the 10 s steps, then unserved
    for k in range(2):
        p.set_inputs({"load_power": 5e3})
        p.step((1 + k) * DT, DT)
    o = p.get_outputs()
    assert o["state_of_charge"] == 0.0
    assert o["energy_unserved"] == pytest.approx(2 * 15e3 * 10.0 - cap)
    assert o["unserved_power"] == pytest.approx(15e3)
    assert o["bus_power"] == pytest.approx(0.97 * 5e3)  # the bus gets only η_reg P
    assert balance(o, 0.9 * cap) == pytest.approx(0.0, abs=1e-6)


def test_eta_b_model_charges_with_battery_efficiency():
    """FLAG E1 variant: stored = η_b × excess on charge, lossless discharge."""
    p = Power(battery_model="eta_b", delivered_power=0.97 * 20e3, battery_capacity=1e7)
    outs = run(p, [{"load_power": 30e3, "mode": GEN}, {"load_power": 10e3, "mode": GEN}])
    assert outs[1]["battery_energy"] - 5e6 == pytest.approx(0.9 * 1e5)
    assert outs[1]["battery_loss_energy"] == pytest.approx(0.1 * 1e5)
    assert outs[2]["battery_energy"] - 5e6 == pytest.approx(0.9 * 1e5 - 1e5)


def test_eta_b_online_level_converges_to_the_balanced_level():
    """Online X = <P> − (1 − η_b) E_ex/T (FLAG E1 variant) converges to the level with η_b E_EXCESS = E_DEFICIT.

    For a 30/10 kW square wave with η_b = 0.9 the exact level solves 0.9 (30 − X) = X − 10:
    X = 37/1.9 kW = 19.474 kW.  The cumulative balance closes more slowly (the start-up
    transient of the running mean stays in the integrals).
    """
    p = Power(battery_model="eta_b", battery_capacity=1e12)
    series = [{"load_power": 30e3 if (k // 10) % 2 == 0 else 10e3, "mode": GEN} for k in range(4000)]
    o = run(p, series)[-1]
    assert o["regulator_demand"] == pytest.approx(37e3 / 1.9, rel=1e-3)
    assert o["leveled_power"] == pytest.approx(0.97 * 37e3 / 1.9, rel=1e-3)
    assert 0.9 * o["energy_excess"] == pytest.approx(o["energy_deficit"], rel=0.03)


def test_thruster_external_source_accounted():
    p = Power()
    outs = run(p, [{"supply_power": 9.7e3, "load_power": 0.0, "mode": THR}] * 3)
    o = outs[-1]
    assert o["source_power"] == pytest.approx(10e3)
    assert o["regulator_loss"] == pytest.approx(300.0)
    assert o["external_energy"] == pytest.approx(3 * 10e3 * 10.0)
    assert o["supply_energy"] == pytest.approx(3 * 9.7e3 * 10.0)
    assert o["state_of_charge"] == 0.5
    assert o["bus_power"] == 0.0
    assert balance(o, p.params["initial_state_of_charge"] * p.params["battery_capacity"]) == pytest.approx(0, abs=1e-6)


def test_thruster_battery_source_drains_and_reports_unserved():
    cap = 2.5e5
    p = Power(thruster_source="battery", battery_capacity=cap, initial_state_of_charge=1.0)
    outs = run(p, [{"supply_power": 9.7e3, "mode": THR}] * 3)
    o = outs[-1]
    # 1e4 W from the battery: 1e5 J per step; 2.5e5 J lasts 2.5 steps
    assert o["state_of_charge"] == 0.0
    assert o["energy_unserved"] == pytest.approx(5e4)
    assert o["supply_energy"] == pytest.approx(0.97 * cap)
    assert o["unserved_power"] == pytest.approx(1e4)
    assert balance(o, cap) == pytest.approx(0.0, abs=1e-6)


def test_idle_holds_charge_and_mixed_mode_levels_over_generating_time_only():
    p = Power()
    series = [{"load_power": 20e3, "mode": LIM}] * 3 + [{"load_power": 0.0, "supply_power": 5e3, "mode": THR}] * 5
    series += [{"load_power": 0.0, "mode": IDLE}] * 2 + [{"load_power": 20e3, "mode": LIM}]
    o = run(p, series)[-1]
    assert o["leveled_power"] == pytest.approx(0.97 * 20e3)  # thrust/idle time does not dilute the mean
    assert o["battery_energy"] == pytest.approx(0.5 * 72e6)


def test_state_roundtrip_reproduces_the_run():
    p = Power(battery_capacity=1e6)
    run(p, [{"load_power": 30e3, "mode": GEN}, {"load_power": 10e3, "mode": GEN}])
    snap = p.get_state()
    p.set_inputs({"load_power": 5e3})
    p.step(2 * DT, DT)
    first = p.get_outputs()
    p.set_state(snap)
    p.set_inputs({"load_power": 5e3})
    p.step(2 * DT, DT)
    assert p.get_outputs() == first


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"battery_capacity": 0.0}, "battery_capacity"),
        ({"regulator_efficiency": 1.5}, "regulator_efficiency"),
        ({"initial_state_of_charge": 1.2}, "initial_state_of_charge"),
        ({"battery_model": "ideal"}, "battery_model"),
        ({"thruster_source": "nuclear"}, "thruster_source"),
    ],
)
def test_parameter_errors_name_the_field(kw, field):
    with pytest.raises(ParameterError, match=field):
        Power(**kw)


def test_bad_mode_input_is_a_step_error():
    from components.contract import StepError

    p = Power()
    with pytest.raises(StepError, match="mode"):
        p.set_inputs({"mode": 42})


def test_battery_step_exact_bound_times():
    st_ = battery_step(energy=90.0, capacity=100.0, terminal_power=5.0, dt=10.0, charge_efficiency=0.5)
    # room 10 J at 2.5 W stored → full after 4 s; 6 s × 5 W spilled
    assert st_.energy == 100.0 and st_.charged == pytest.approx(20.0) and st_.spilled == pytest.approx(30.0)
    assert st_.loss == pytest.approx(10.0) and st_.active_fraction == pytest.approx(0.4) and st_.at_bound
    st2 = battery_step(energy=30.0, capacity=100.0, terminal_power=-10.0, dt=10.0)
    assert st2.energy == 0.0 and st2.discharged == pytest.approx(30.0) and st2.unserved == pytest.approx(70.0)


def test_leveled_regulator_input_limits():
    assert leveled_regulator_input(20e3, 5e6, 1e3, "literal") == 20e3
    assert leveled_regulator_input(20e3, 5e6, 1e3, "eta_b", 0.9) == pytest.approx(20e3 - 0.1 * 5e6 / 1e3)
    assert leveled_regulator_input(20e3, 5e6, 1e3, "eta_b", 1.0) == 20e3


def test_battery_mass_output():
    assert Power(battery_capacity=50 * 3600 * 10).get_outputs()["battery_mass"] == 0.0  # before initialize
    p = Power(battery_capacity=AG_FE_SPECIFIC_ENERGY * 10)
    run(p, [{"load_power": 1.0, "mode": GEN}])
    assert p.get_outputs()["battery_mass"] == pytest.approx(10.0)


_step_inputs = st.tuples(
    st.sampled_from([GEN, LIM, THR, int(Mode.THRUSTER_CURRENT), int(Mode.BARE_THRUSTER), IDLE]),
    st.floats(min_value=0.0, max_value=1e5, allow_nan=False),
    st.floats(min_value=0.0, max_value=1e5, allow_nan=False),
    st.integers(min_value=1, max_value=120),  # s
)


@settings(max_examples=150, deadline=None)
@given(
    seq=st.lists(_step_inputs, min_size=1, max_size=60),
    capacity=st.floats(min_value=1e3, max_value=1e8),
    soc0=st.floats(min_value=0.0, max_value=1.0),
    model=st.sampled_from(["literal", "eta_b"]),
    source=st.sampled_from(["external", "battery"]),
    fixed=st.sampled_from([0.0, 5e3, 4e4]),
)
def test_property_soc_bounded_and_energy_conserved(seq, capacity, soc0, model, source, fixed):
    p = Power(
        battery_capacity=capacity,
        initial_state_of_charge=soc0,
        battery_model=model,
        thruster_source=source,
        delivered_power=fixed,
    )
    mode, lp, sp, _ = seq[0]
    p.set_inputs({"mode": mode, "load_power": lp, "supply_power": sp})
    p.initialize(0)
    e0 = soc0 * capacity
    t = 0
    scale = capacity  # magnitude of the energies involved, for the round-off tolerance
    for mode, lp, sp, dt_s in seq:
        p.set_inputs({"mode": mode, "load_power": lp, "supply_power": sp})
        dt = dt_s * NS_PER_S
        p.step(t, dt)
        t += dt
        scale += (lp + sp + 2.0 * fixed) * dt_s
        o = p.get_outputs()
        assert 0.0 <= o["state_of_charge"] <= 1.0
        assert 0.0 <= o["battery_energy"] <= capacity * (1 + 1e-12)
        for key in ("energy_spilled", "energy_unserved", "regulator_loss_energy", "battery_loss_energy"):
            assert o[key] >= 0.0
        assert math.isclose(balance(o, e0), 0.0, abs_tol=1e-9 * scale)
