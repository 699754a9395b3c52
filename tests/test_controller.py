"""Controller component: strategies, mixed-mode switching, battery protection (thesis §4.3; model-notes §14)."""

from __future__ import annotations

import random

import pytest

from components.contract import NS_PER_S, ParameterError, StepError
from components.controller import PROTECTION_EMPTY, PROTECTION_FULL, PROTECTION_NONE, STRATEGIES, Controller
from components.modes import Mode

DT = 10 * NS_PER_S
REQUIRED_OUTPUTS = {
    "mode",
    "setpoint_cmd",
    "power_upper_cmd",
    "power_lower_cmd",
    "ion_current_cmd",
    "ion_current_cap_cmd",
    "thrust_cap_cmd",
}


def evaluate(c: Controller, inputs: dict | None = None, t0: bool = True) -> dict:
    if inputs:
        c.set_inputs(inputs)
    if t0:
        c.initialize(0)
    else:
        c.step(c.time_ns, DT)
    return c.get_outputs()


def test_declares_exactly_the_design_outputs_and_inputs():
    outs = set(Controller.output_signals())
    assert REQUIRED_OUTPUTS <= outs
    ins = Controller.input_signals()
    sources = {k: s.source for k, s in ins.items()}
    assert sources["in_eclipse"] == "environment.in_eclipse"
    assert sources["state_of_charge"] == "power.state_of_charge"
    for k in ("load_power", "supply_power", "thrust", "p_max_available"):
        assert sources[k] == f"tether.{k}"


def test_defaults_are_the_thesis_control_figures():
    p = Controller().params
    assert p["strategy"] == "max_power"
    assert (p["power_upper"], p["power_lower"]) == (20e3, 19.5e3)
    assert (p["ion_current"], p["ion_current_cap"]) == (1.0, 2.0)  # FLAG K1
    assert p["battery_protection"] is False


@pytest.mark.parametrize(
    "strategy, mode, setpoint",
    [
        ("max_power", Mode.GENERATOR_MAX_POWER, 0.0),
        ("limited", Mode.GENERATOR_LIMITED, 0.0),
        ("thruster_current", Mode.THRUSTER_CURRENT, 5.0),
        ("thruster_voltage", Mode.THRUSTER_VOLTAGE, 6000.0),
        ("thruster_power", Mode.THRUSTER_POWER, 20e3),
        ("thruster_thrust", Mode.THRUSTER_THRUST, 0.5),
        ("bare_thruster", Mode.BARE_THRUSTER, 0.0),
        ("idle", Mode.IDLE, 0.0),
    ],
)
def test_every_strategy_outputs(strategy, mode, setpoint):
    kw = {"strategy": strategy, "power_upper": 25e3, "power_lower": 24.5e3, "thrust_cap": 1.5}
    if setpoint:
        kw["setpoint"] = setpoint
    for in_eclipse in (False, True):
        o = evaluate(Controller(**kw), {"in_eclipse": in_eclipse, "state_of_charge": 0.01})
        assert o["mode"] == int(mode)
        assert isinstance(o["mode"], int)
        assert o["setpoint_cmd"] == setpoint
        assert (o["power_upper_cmd"], o["power_lower_cmd"]) == (25e3, 24.5e3)
        assert (o["ion_current_cmd"], o["ion_current_cap_cmd"]) == (1.0, 2.0)
        assert o["thrust_cap_cmd"] == 1.5
        assert o["protection_state"] == PROTECTION_NONE


def test_mixed_mode_switches_on_eclipse():
    """§14.4, FLAG K5: generate (UL/LL) in the shadow, thrust at constant power in sunlight."""
    c = Controller(strategy="mixed", mixed_thrust_power=12e3, mixed_power_upper=25e3, mixed_power_lower=24.5e3)
    seq = [False, False, True, True, True, False]
    o = evaluate(c, {"in_eclipse": seq[0]})
    got = [o]
    for ecl in seq[1:]:
        got.append(evaluate(c, {"in_eclipse": ecl}, t0=False))
    for ecl, o in zip(seq, got):
        if ecl:
            assert o["mode"] == int(Mode.GENERATOR_LIMITED)
            assert (o["power_upper_cmd"], o["power_lower_cmd"]) == (25e3, 24.5e3)
            assert o["setpoint_cmd"] == 0.0
        else:
            assert o["mode"] == int(Mode.THRUSTER_POWER)
            assert o["setpoint_cmd"] == 12e3


def test_full_battery_protection_with_hysteresis():
    """SoC > soc_high → generator limited to the bus demand; released only below soc_high_release."""
    c = Controller(strategy="max_power", battery_protection=True, soc_high=0.95, soc_high_release=0.9)
    demand = 18e3
    socs = [0.5, 0.94, 0.96, 0.93, 0.91, 0.89, 0.93, 0.96]
    expected = [False, False, True, True, True, False, False, True]
    o = evaluate(c, {"state_of_charge": socs[0], "regulator_demand": demand})
    outs = [o]
    for soc in socs[1:]:
        outs.append(evaluate(c, {"state_of_charge": soc}, t0=False))
    for o, active in zip(outs, expected):
        if active:
            assert o["mode"] == int(Mode.GENERATOR_LIMITED)
            assert o["power_upper_cmd"] == demand
            assert o["power_lower_cmd"] == 0.0
            assert o["protection_state"] == PROTECTION_FULL
        else:
            assert o["mode"] == int(Mode.GENERATOR_MAX_POWER)
            assert o["protection_state"] == PROTECTION_NONE


def test_full_battery_protection_keeps_the_lower_of_ul_and_demand():
    c = Controller(strategy="limited", power_upper=20e3, power_lower=19.5e3, battery_protection=True)
    o = evaluate(c, {"state_of_charge": 0.99, "regulator_demand": 25e3})
    assert o["power_upper_cmd"] == 20e3 and o["power_lower_cmd"] == 0.0
    o = evaluate(c, {"state_of_charge": 0.99, "regulator_demand": 15e3}, t0=False)
    assert o["power_upper_cmd"] == 15e3


def test_protection_disabled_by_default_leaves_thesis_behaviour():
    c = Controller(strategy="max_power")
    o = evaluate(c, {"state_of_charge": 1.0, "regulator_demand": 1e3})
    assert o["mode"] == int(Mode.GENERATOR_MAX_POWER) and o["protection_state"] == PROTECTION_NONE
    c = Controller(strategy="thruster_power", setpoint=10e3)
    o = evaluate(c, {"state_of_charge": 0.0})
    assert o["setpoint_cmd"] == 10e3


@pytest.mark.parametrize(
    "strategy, setpoint, mode, reduced",
    [
        ("thruster_current", 8.0, Mode.THRUSTER_CURRENT, 4.0),
        ("thruster_power", 20e3, Mode.THRUSTER_POWER, 10e3),
        ("thruster_thrust", 0.6, Mode.THRUSTER_THRUST, 0.3),
        ("thruster_voltage", 6000.0, Mode.THRUSTER_POWER, 7.5e3),  # half the latched 15 kW
    ],
)
def test_low_battery_reduces_thruster_setpoint_with_hysteresis(strategy, setpoint, mode, reduced):
    c = Controller(strategy=strategy, setpoint=setpoint, battery_protection=True, soc_low=0.2, soc_low_release=0.3)
    o = evaluate(c, {"state_of_charge": 0.5, "supply_power": 15e3, "thrust": 0.8})
    assert o["setpoint_cmd"] == setpoint
    o = evaluate(c, {"state_of_charge": 0.19}, t0=False)
    assert o["mode"] == int(mode) and o["setpoint_cmd"] == pytest.approx(reduced)
    assert o["protection_state"] == PROTECTION_EMPTY
    # the reduced operating point feeds back; the latch holds the entry value
    o = evaluate(c, {"state_of_charge": 0.25, "supply_power": 7.5e3}, t0=False)
    assert o["setpoint_cmd"] == pytest.approx(reduced)
    o = evaluate(c, {"state_of_charge": 0.31}, t0=False)
    assert o["setpoint_cmd"] == setpoint and o["protection_state"] == PROTECTION_NONE


def test_low_battery_fraction_zero_switches_thruster_off():
    c = Controller(strategy="thruster_power", setpoint=10e3, battery_protection=True, low_soc_setpoint_fraction=0.0)
    o = evaluate(c, {"state_of_charge": 0.1})
    assert o["mode"] == int(Mode.IDLE) and o["setpoint_cmd"] == 0.0


def test_low_battery_bare_thruster_scales_thrust_cap_or_latched_thrust():
    c = Controller(strategy="bare_thruster", thrust_cap=2.0, battery_protection=True)
    assert evaluate(c, {"state_of_charge": 0.1})["thrust_cap_cmd"] == pytest.approx(1.0)
    c = Controller(strategy="bare_thruster", battery_protection=True)  # uncapped: latch the thrust
    o = evaluate(c, {"state_of_charge": 0.1, "thrust": 3.0})
    assert o["mode"] == int(Mode.BARE_THRUSTER) and o["thrust_cap_cmd"] == pytest.approx(1.5)


def test_mixed_mode_low_battery_latches_at_first_thrusting_step():
    c = Controller(strategy="mixed", mixed_thrust_power=12e3, battery_protection=True)
    o = evaluate(c, {"in_eclipse": True, "state_of_charge": 0.1, "supply_power": 0.0})
    assert o["mode"] == int(Mode.GENERATOR_LIMITED)  # low SoC does not touch the generator
    o = evaluate(c, {"in_eclipse": False}, t0=False)
    assert o["mode"] == int(Mode.THRUSTER_POWER) and o["setpoint_cmd"] == pytest.approx(6e3)


def test_state_roundtrip_restores_protection_memory():
    c = Controller(strategy="max_power", battery_protection=True)
    evaluate(c, {"state_of_charge": 0.97, "regulator_demand": 10e3})
    snap = c.get_state()
    assert evaluate(c, {"state_of_charge": 0.5}, t0=False)["protection_state"] == PROTECTION_NONE
    c.set_state(snap)
    assert evaluate(c, {"state_of_charge": 0.92}, t0=False)["protection_state"] == PROTECTION_FULL


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"strategy": "turbo"}, "strategy"),
        ({"strategy": "thruster_current"}, "setpoint"),
        ({"strategy": "thruster_voltage", "setpoint": 0.0}, "setpoint"),
        ({"strategy": "limited", "power_upper": 10e3, "power_lower": 12e3}, "power_lower"),
        ({"strategy": "limited", "power_upper": 0.0, "power_lower": 0.0}, "power_upper"),
        ({"strategy": "mixed"}, "mixed_thrust_power"),
        ({"strategy": "fixed_load"}, "load_resistance"),
        ({"strategy": "mixed", "mixed_thrust_power": 1e3, "mixed_power_lower": 3e4}, "mixed_power_lower"),
        ({"ion_current": 2.5}, "ion_current_cap"),
        ({"power_upper": -1.0}, "power_upper"),
        ({"soc_low": 0.5, "soc_low_release": 0.4}, "soc_low_release"),
        ({"soc_high": 0.85}, "soc_high"),
        ({"low_soc_setpoint_fraction": 1.5}, "low_soc_setpoint_fraction"),
    ],
)
def test_parameter_errors_name_the_field(kw, field):
    with pytest.raises(ParameterError, match=field):
        Controller(**kw)


def test_all_problems_reported_at_once():
    with pytest.raises(ParameterError) as exc:
        Controller(strategy="mixed", ion_current=3.0, soc_high=0.5)
    fields = {p.field for p in exc.value.problems}
    assert {"mixed_thrust_power", "ion_current_cap", "soc_high"} <= fields


def test_bad_input_is_a_step_error():
    c = Controller()
    with pytest.raises(StepError, match="in_eclipse"):
        c.set_inputs({"in_eclipse": "maybe"})


def test_fixed_load_commands_the_resistor_and_is_not_limited_by_the_battery():
    c = Controller(strategy="fixed_load", load_resistance=180.0, battery_protection=True)
    o = evaluate(c, {"state_of_charge": 0.99})  # a full battery limits only regulated generators
    assert o["mode"] == int(Mode.GENERATOR_FIXED_LOAD) and o["load_resistance_cmd"] == 180.0
    assert o["protection_state"] == PROTECTION_NONE and o["setpoint_cmd"] == 0.0
    assert evaluate(Controller(strategy="max_power", load_resistance=180.0))["load_resistance_cmd"] == 0.0


@pytest.mark.parametrize("strategy", list(STRATEGIES))
@pytest.mark.parametrize("protection", [False, True])
def test_kept_commands_are_the_evaluated_ones(strategy, protection):
    """Without the protection a step reuses the outputs of the first step with the same eclipse
    flag (``_commands``); every step's outputs must be those :meth:`Controller._evaluate` gives
    (same values, same types), whatever the other inputs do; with the protection nothing is kept."""
    kw = {"strategy": strategy, "battery_protection": protection, "setpoint": 3.0, "load_resistance": 150.0}
    kw |= {"mixed_thrust_power": 9e3, "thrust_cap": 2.5}
    c, ref = Controller(**kw), Controller(**kw)
    rng = random.Random(strategy)
    for k in range(60):
        inputs = {
            "in_eclipse": rng.random() < 0.4,
            "state_of_charge": rng.random(),
            "supply_power": rng.uniform(0.0, 2e4),
            "thrust": rng.uniform(0.0, 3.0),
            "regulator_demand": rng.uniform(0.0, 3e4),
            "load_power": rng.uniform(0.0, 3e4),
        }
        for x in (c, ref):
            x.set_inputs(inputs)
            if k == 0:
                x.initialize(0)
        c.step(k * DT, DT)
        ref._evaluate()  # the reference: the strategy (and protection) evaluated at every step
        assert [(type(v), v) for v in c.outputs.values()] == [(type(v), v) for v in ref.outputs.values()]
        assert c.get_state()["hidden"] == ref.get_state()["hidden"]
    assert (c._commands is None) == protection
    if not protection:
        assert set(c._commands) <= {False, True} and c._commands
