"""The controller component: the supervisory loop of the control split (thesis §4.3, §5.3.2, §5.7, §5.8;
model-notes §14; docs/design.md "Control split").

Each macro step the controller picks the operating mode (:class:`components.modes.Mode`) and
its set points; the tether's operating-point solver (the regulator's fast inner loop) then
finds the electrical operating point that meets them.  Strategies (parameter ``strategy``):

* ``max_power`` → GENERATOR_MAX_POWER: maximum load power (eqs 140–141).
* ``fixed_load`` → GENERATOR_FIXED_LOAD: the circuit closes through the fixed resistor
  ``load_resistance`` (Ω); current, load power and efficiency follow from eq. 4a with
  V_load = I R_L, no maximum-power tracking (a TEMPEST-style generator).
* ``limited`` → GENERATOR_LIMITED: UL = ``power_upper``, LL = ``power_lower`` (§14.2, FLAGs
  K1–K3; LL = 0 means no lower limit); the tether ramps I_ia0 up to ``ion_current_cap``.
* ``thruster_current`` → THRUSTER_CURRENT: ``setpoint`` in A (eq. 4d).
* ``thruster_voltage`` → THRUSTER_VOLTAGE: ``setpoint`` in V (eq. 4d; off when too low).
* ``thruster_power`` → THRUSTER_POWER: ``setpoint`` in W (eq. 4d with I V_PS = P).
* ``thruster_thrust`` → THRUSTER_THRUST: ``setpoint`` in N (|F| = I L B sin θ, FLAG K4).
* ``bare_thruster`` → BARE_THRUSTER: φ_A = 0 with the thrust cap ``thrust_cap`` (N, 0 = no
  cap; 100 m shortening in the tether, §5.7.2).
* ``mixed`` (eq. 139, FLAG K5): in eclipse GENERATOR_LIMITED with UL/LL =
  ``mixed_power_upper``/``mixed_power_lower``; in sunlight THRUSTER_POWER at
  ``mixed_thrust_power`` (W, the constant supply power P_thr of eq. 139).
* ``idle`` → IDLE: open circuit.

The commands are the outputs ``setpoint_cmd``, ``power_upper_cmd``, ``power_lower_cmd``,
``ion_current_cmd``, ``ion_current_cap_cmd`` and ``thrust_cap_cmd`` (the ``_cmd`` suffix keeps
them apart from the parameters of the same quantity: an output may differ from its parameter,
e.g. in mixed mode or under battery protection).  Outputs that do not apply to the mode (UL/LL
in a thruster mode, the thrust cap outside the bare thruster) carry the configured value and
are ignored by the tether; ``setpoint_cmd`` is 0 outside the thruster modes.  The ion-current
command follows ``ion_current`` (nominal I_ia0 = 1 A) and its cap ``ion_current_cap`` (FLAG K1:
2 A), passed through in every mode.

Battery protection (``battery_protection``, off by default so the thesis runs are unchanged):
a supervisory feature with memory and hysteresis, of the kind a bus power engineer expects:

* **full battery** — when the state of charge rises above ``soc_high`` in a generator mode,
  the generator is switched to GENERATOR_LIMITED with its upper limit lowered to what the
  bus needs, ``regulator_demand`` = P_D/η_reg (from the power component), and no lower limit,
  so it stops charging the battery instead of spilling; released when the state of charge
  falls below ``soc_high_release``.  A fixed-load generator (``fixed_load``) has no regulator to
  limit and is left as it is.
* **empty battery** — when the state of charge falls below ``soc_low`` in a thruster mode
  (relevant when the thruster is fed by the battery, ``power.thruster_source = battery``),
  the supply set point is reduced by ``low_soc_setpoint_fraction`` (current, power and
  thrust set points scaled; a constant-voltage thruster is switched to constant power at the
  fraction of the supply power latched on entry, since a voltage cannot be scaled below the
  EMF; a bare thruster's thrust cap is scaled, the thrust latched on entry if uncapped);
  fraction 0 switches the thruster off (IDLE).  Released when the state of charge rises
  above ``soc_low_release``.

Without the battery protection the commands depend on the parameters and, for ``mixed``, on
the eclipse flag alone: a step reuses the outputs that :meth:`Controller._evaluate` (the
reference, run at the first step with each truth value of ``in_eclipse``) gave, the same values.

Inputs ``load_power`` and ``p_max_available`` are part of the supervisory interface (an
external hardware-in-the-loop controller needs them) and are recorded but not used by the
built-in strategies.
"""

from __future__ import annotations

from typing import Any, ClassVar

from components.contract import Component, FieldProblem, Kind, choice, inp, out, par
from components.modes import GENERATOR_MODES, THRUSTER_MODES, Mode

STRATEGIES = (
    "max_power",
    "limited",
    "fixed_load",
    "thruster_current",
    "thruster_voltage",
    "thruster_power",
    "thruster_thrust",
    "bare_thruster",
    "mixed",
    "idle",
)

#: strategy → mode, for the strategies with a fixed mode
_FIXED_MODE = {
    "max_power": Mode.GENERATOR_MAX_POWER,
    "limited": Mode.GENERATOR_LIMITED,
    "fixed_load": Mode.GENERATOR_FIXED_LOAD,
    "thruster_current": Mode.THRUSTER_CURRENT,
    "thruster_voltage": Mode.THRUSTER_VOLTAGE,
    "thruster_power": Mode.THRUSTER_POWER,
    "thruster_thrust": Mode.THRUSTER_THRUST,
    "bare_thruster": Mode.BARE_THRUSTER,
    "idle": Mode.IDLE,
}
#: unit of ``setpoint`` for the thruster strategies that use it
_SETPOINT_UNIT = {"thruster_current": "A", "thruster_voltage": "V", "thruster_power": "W", "thruster_thrust": "N"}

#: generator modes whose regulator the full-battery protection can limit (a fixed resistor has none)
_REGULATED_GENERATOR_MODES = GENERATOR_MODES - {Mode.GENERATOR_FIXED_LOAD}

#: values of the ``protection_state`` output
PROTECTION_NONE = 0
PROTECTION_FULL = 1  #: generator upper limit lowered to the bus demand
PROTECTION_EMPTY = 2  #: thruster supply set point reduced

_MODE_CHOICES = tuple(int(m) for m in Mode)

#: real-valued command outputs (the tether's inputs of the same names)
_COMMAND_OUTPUTS = (
    "setpoint_cmd",
    "power_upper_cmd",
    "power_lower_cmd",
    "ion_current_cmd",
    "ion_current_cap_cmd",
    "thrust_cap_cmd",
    "load_resistance_cmd",
)


class Controller(Component):
    """Supervisory controller: mode and set points each macro step (§4.3, model-notes §14, FLAGs K1–K5)."""

    name = "controller"

    SIGNALS = (
        # --- parameters ---------------------------------------------------------------
        choice("strategy", "control strategy", STRATEGIES, "max_power"),
        par("power_upper", "W", "generator upper limit UL on the load power I² R_L (§14.2, FLAG K3)", 20.0e3, min=0.0),
        par("power_lower", "W", "generator lower limit LL (0 = no lower limit; FLAGs K1, K2)", 19.5e3, min=0.0),
        par("setpoint", "", "thruster set point: A (current), V (voltage), W (power) or N (thrust)", 0.0, min=0.0),
        par("ion_current", "A", "nominal contactor ion current I_ia0 (§14.2)", 1.0, min=0.0),
        par("ion_current_cap", "A", "cap of the I_ia0 ramp below LL (FLAG K1)", 2.0, min=0.0, flag="K1"),
        par("thrust_cap", "N", "bare-thruster thrust cap F_max (§5.7.2); 0 = no cap", 0.0, min=0.0),
        par(
            "load_resistance",
            "ohm",
            "fixed load resistance R_L of strategy fixed_load (required > 0 there; eq. 4a)",
            0.0,
            min=0.0,
            max=1.0e9,
        ),
        par(
            "mixed_thrust_power",
            "W",
            "mixed mode: constant supply power in sunlight, P_thr of eq. 139 (required > 0 for mixed)",
            0.0,
            min=0.0,
            flag="K5",
        ),
        par("mixed_power_upper", "W", "mixed mode: generator UL in eclipse", 20.0e3, min=0.0, flag="K5"),
        par("mixed_power_lower", "W", "mixed mode: generator LL in eclipse (0 = none)", 19.5e3, min=0.0, flag="K5"),
        par(
            "battery_protection",
            "",
            "enable the state-of-charge protection (off: thesis behaviour)",
            False,
            kind=Kind.BOOLEAN,
        ),
        par(
            "soc_high", "1", "protection: engage generator limiting above this state of charge", 0.95, min=0.0, max=1.0
        ),
        par(
            "soc_high_release",
            "1",
            "protection: release generator limiting below this state of charge",
            0.90,
            min=0.0,
            max=1.0,
        ),
        par("soc_low", "1", "protection: reduce thruster supply below this state of charge", 0.20, min=0.0, max=1.0),
        par(
            "soc_low_release",
            "1",
            "protection: release the thruster reduction above this state of charge",
            0.30,
            min=0.0,
            max=1.0,
        ),
        par(
            "low_soc_setpoint_fraction",
            "1",
            "protection: fraction of the thruster set point kept when the battery is low (0 = thruster off)",
            0.5,
            min=0.0,
            max=1.0,
        ),
        # --- inputs -------------------------------------------------------------------
        inp(
            "in_eclipse",
            "",
            "vehicle in the Earth's shadow (FLAG T2, K5)",
            "environment.in_eclipse",
            start=False,
            kind=Kind.BOOLEAN,
        ),
        inp(
            "load_power", "W", "tether load power (recorded, not used by the built-in strategies)", "tether.load_power"
        ),
        inp("supply_power", "W", "tether supply power (latched by the low-battery protection)", "tether.supply_power"),
        inp("thrust", "N", "tether thrust magnitude |F| (latched by the low-battery protection)", "tether.thrust"),
        inp(
            "p_max_available",
            "W",
            "maximum power available at nominal I_ia0 (recorded, not used)",
            "tether.p_max_available",
        ),
        inp("state_of_charge", "1", "battery state of charge", "power.state_of_charge", start=0.5),
        inp("regulator_demand", "W", "regulator input the bus needs, P_D/η_reg", "power.regulator_demand"),
        # --- outputs (design.md) ------------------------------------------------------
        out(
            "mode",
            "",
            "operating mode (components.modes.Mode)",
            int(Mode.GENERATOR_MAX_POWER),
            kind=Kind.INTEGER,
            choices=_MODE_CHOICES,
        ),
        out("setpoint_cmd", "", "commanded thruster set point in the mode's unit (A, V, W, N); 0 in other modes"),
        out("power_upper_cmd", "W", "commanded generator upper limit UL (load power)"),
        out("power_lower_cmd", "W", "commanded generator lower limit LL (0 = none)"),
        out("ion_current_cmd", "A", "commanded nominal ion current I_ia0"),
        out("ion_current_cap_cmd", "A", "commanded cap of the I_ia0 ramp (FLAG K1)"),
        out("thrust_cap_cmd", "N", "commanded bare-thruster thrust cap (0 = none)"),
        out("load_resistance_cmd", "ohm", "commanded fixed load resistance R_L (GENERATOR_FIXED_LOAD; 0 otherwise)"),
        # --- further outputs ----------------------------------------------------------
        out(
            "protection_state",
            "",
            "battery protection: 0 none, 1 generator limited (full), 2 thruster reduced (low)",
            0,
            kind=Kind.INTEGER,
            choices=(PROTECTION_NONE, PROTECTION_FULL, PROTECTION_EMPTY),
        ),
    )

    STATE_ATTRS: ClassVar[tuple[str, ...]] = ("_full_active", "_low_active", "_latched_supply", "_latched_thrust")

    @classmethod
    def modes_of(cls, params: dict[str, Any]) -> frozenset[Mode]:
        """Every mode the controller may command with these parameters (strategy, eq. 139's
        two modes for ``mixed``, and the battery protection's substitutes)."""
        strategy = params.get("strategy", "max_power")
        modes = {Mode.GENERATOR_LIMITED, Mode.THRUSTER_POWER} if strategy == "mixed" else {_FIXED_MODE[strategy]}
        if params.get("battery_protection"):
            if modes & GENERATOR_MODES:
                modes.add(Mode.GENERATOR_LIMITED)
            if modes & THRUSTER_MODES:
                modes.add(Mode.IDLE)
                if Mode.THRUSTER_VOLTAGE in modes:
                    modes.add(Mode.THRUSTER_POWER)
        return frozenset(modes)

    @classmethod
    def strategies_for(cls, supported: frozenset[Mode]) -> list[str]:
        """The strategies whose modes are all in ``supported`` (protection off)."""
        return [s for s in STRATEGIES if cls.modes_of({"strategy": s}) <= supported]

    def _validate_parameters(self) -> list[FieldProblem]:
        p = self.params
        problems: list[FieldProblem] = []
        strategy = p["strategy"]
        if strategy in _SETPOINT_UNIT and not p["setpoint"] > 0.0:
            problems.append(
                FieldProblem("setpoint", p["setpoint"], f"must be > 0 {_SETPOINT_UNIT[strategy]} for {strategy}")
            )
        if strategy == "fixed_load" and not p["load_resistance"] > 0.0:
            problems.append(
                FieldProblem("load_resistance", p["load_resistance"], "must be > 0 ohm for strategy fixed_load")
            )
        if strategy == "limited":
            if not p["power_upper"] > 0.0:
                problems.append(FieldProblem("power_upper", p["power_upper"], "must be > 0 W for strategy limited"))
            if p["power_lower"] > p["power_upper"]:
                problems.append(
                    FieldProblem("power_lower", p["power_lower"], f"must be ≤ power_upper = {p['power_upper']} W")
                )
        if strategy == "mixed":
            if not p["mixed_thrust_power"] > 0.0:
                problems.append(
                    FieldProblem("mixed_thrust_power", p["mixed_thrust_power"], "must be > 0 W for strategy mixed")
                )
            if not p["mixed_power_upper"] > 0.0:
                problems.append(
                    FieldProblem("mixed_power_upper", p["mixed_power_upper"], "must be > 0 W for strategy mixed")
                )
            if p["mixed_power_lower"] > p["mixed_power_upper"]:
                problems.append(
                    FieldProblem(
                        "mixed_power_lower",
                        p["mixed_power_lower"],
                        f"must be ≤ mixed_power_upper = {p['mixed_power_upper']} W",
                    )
                )
        if p["ion_current_cap"] < p["ion_current"]:
            problems.append(
                FieldProblem("ion_current_cap", p["ion_current_cap"], f"must be ≥ ion_current = {p['ion_current']} A")
            )
        if not p["soc_low"] < p["soc_low_release"]:
            problems.append(
                FieldProblem("soc_low_release", p["soc_low_release"], f"must be > soc_low = {p['soc_low']}")
            )
        if not p["soc_low_release"] <= p["soc_high_release"]:
            problems.append(
                FieldProblem(
                    "soc_high_release", p["soc_high_release"], f"must be ≥ soc_low_release = {p['soc_low_release']}"
                )
            )
        if not p["soc_high_release"] < p["soc_high"]:
            problems.append(
                FieldProblem("soc_high", p["soc_high"], f"must be > soc_high_release = {p['soc_high_release']}")
            )
        return problems

    def _setup(self) -> None:
        #: without the battery protection the commands are a function of the parameters and of
        #: the eclipse flag alone: :meth:`_evaluate`'s outputs, kept per truth value of
        #: ``in_eclipse`` at their first evaluation (see :meth:`_step`); None with the protection
        self._commands: dict[bool, dict[str, Any]] | None = None if self.params["battery_protection"] else {}
        self._reset()

    def _reset(self) -> None:
        self._full_active = False
        self._low_active = False
        self._latched_supply = 0.0
        self._latched_thrust = 0.0

    # ----------------------------------------------------------------------------------

    def _initialize(self, t_ns: int) -> None:
        self._reset()
        self._evaluate()

    def _step(self, t_ns: int, dt_ns: int) -> None:
        """:meth:`_evaluate`, or without the battery protection its outputs of the first step with
        the same truth value of ``in_eclipse`` (the same values: nothing else enters them)."""
        commands = self._commands
        if commands is None:
            self._evaluate()
            return
        key = bool(self.inputs["in_eclipse"])
        known = commands.get(key)
        if known is None:
            self._evaluate()
            commands[key] = dict(self.outputs)
        else:
            self.outputs.update(known)

    def _base_command(self) -> dict[str, Any]:
        """Mode and set points of the strategy alone (no protection)."""
        p = self.params
        strategy = p["strategy"]
        cmd: dict[str, Any] = {
            "setpoint_cmd": 0.0,
            "power_upper_cmd": p["power_upper"],
            "power_lower_cmd": p["power_lower"],
            "ion_current_cmd": p["ion_current"],
            "ion_current_cap_cmd": p["ion_current_cap"],
            "thrust_cap_cmd": p["thrust_cap"],
            "load_resistance_cmd": p["load_resistance"] if strategy == "fixed_load" else 0.0,
        }
        if strategy == "mixed":
            if self.inputs["in_eclipse"]:  # FLAG K5: generate in the shadow
                cmd["mode"] = Mode.GENERATOR_LIMITED
                cmd["power_upper_cmd"] = p["mixed_power_upper"]
                cmd["power_lower_cmd"] = p["mixed_power_lower"]
            else:  # thrust in sunlight at the constant supply power of eq. 139
                cmd["mode"] = Mode.THRUSTER_POWER
                cmd["setpoint_cmd"] = p["mixed_thrust_power"]
            return cmd
        cmd["mode"] = _FIXED_MODE[strategy]
        if strategy in _SETPOINT_UNIT:
            cmd["setpoint_cmd"] = p["setpoint"]
        return cmd

    def _update_protection(self, mode: Mode) -> None:
        """Hysteresis of the two battery-protection latches."""
        p = self.params
        soc = float(self.inputs["state_of_charge"])
        if self._full_active:
            if soc < p["soc_high_release"]:
                self._full_active = False
        elif soc > p["soc_high"]:
            self._full_active = True
        if self._low_active:
            if soc > p["soc_low_release"]:
                self._low_active = False
                self._latched_supply = 0.0
                self._latched_thrust = 0.0
        elif soc < p["soc_low"]:
            self._low_active = True
        if self._low_active and mode in THRUSTER_MODES and self._latched_supply <= 0.0:
            # latch the thruster's operating point at the first thrusting step of the episode
            # (used by the constant-voltage and uncapped bare thrusters)
            self._latched_supply = max(float(self.inputs["supply_power"]), 0.0)
            self._latched_thrust = max(float(self.inputs["thrust"]), 0.0)

    def _evaluate(self) -> None:
        cmd = self._base_command()
        mode = Mode(cmd["mode"])
        state = PROTECTION_NONE
        if self.params["battery_protection"]:
            self._update_protection(mode)
            demand = float(self.inputs["regulator_demand"])
            if self._full_active and mode in _REGULATED_GENERATOR_MODES and demand > 0.0:
                upper = demand if mode is Mode.GENERATOR_MAX_POWER else min(cmd["power_upper_cmd"], demand)
                cmd["mode"] = mode = Mode.GENERATOR_LIMITED
                cmd["power_upper_cmd"] = upper
                cmd["power_lower_cmd"] = 0.0
                state = PROTECTION_FULL
            elif self._low_active and mode in THRUSTER_MODES:
                self._reduce_thruster(cmd, mode)
                state = PROTECTION_EMPTY
        o = self.outputs
        o["mode"] = int(cmd["mode"])
        for key in _COMMAND_OUTPUTS:
            o[key] = float(cmd[key])
        o["protection_state"] = state

    def _reduce_thruster(self, cmd: dict[str, Any], mode: Mode) -> None:
        """Low-battery reduction of the thruster supply set point (see the module docstring)."""
        frac = self.params["low_soc_setpoint_fraction"]
        if frac <= 0.0:
            cmd["mode"] = Mode.IDLE
            cmd["setpoint_cmd"] = 0.0
            return
        if mode in (Mode.THRUSTER_CURRENT, Mode.THRUSTER_POWER, Mode.THRUSTER_THRUST):
            cmd["setpoint_cmd"] = frac * cmd["setpoint_cmd"]
        elif mode is Mode.THRUSTER_VOLTAGE:
            if self._latched_supply > 0.0:
                cmd["mode"] = Mode.THRUSTER_POWER
                cmd["setpoint_cmd"] = frac * self._latched_supply
            else:  # thruster was off at entry: keep it off
                cmd["mode"] = Mode.IDLE
                cmd["setpoint_cmd"] = 0.0
        elif mode is Mode.BARE_THRUSTER:
            base = cmd["thrust_cap_cmd"] if cmd["thrust_cap_cmd"] > 0.0 else self._latched_thrust
            if base > 0.0:
                cmd["thrust_cap_cmd"] = frac * base
            else:
                cmd["mode"] = Mode.IDLE
