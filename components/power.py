"""The power component: regulator and Ag-Fe battery of the tether bus (thesis §2.7, §4.3; model-notes §11.1).

Generator modes (``mode`` ∈ GENERATOR_MAX_POWER, GENERATOR_LIMITED)
    The tether's load power P (= I² R_L, the regulator input, FLAG K3) enters a 97 %
    regulator that delivers a constant, *leveled* power P_D to the bus.  The bus therefore
    draws X = P_D/η_reg from the regulator input and the battery takes the difference
    b = P − X (> 0 charging, < 0 discharging), as in eq. 137.  P_D is the parameter
    ``delivered_power`` (the power reaching the bus at each instant is the output
    ``bus_power``) or, when that is 0 (default), eq. 137's P_D = η_reg <P>
    computed online from the running time mean of P over the generating time (FLAG E1
    ``eta_b``: X = <P> − (1 − η_b) E_EXCESS/T, see
    :func:`components.models.battery.leveled_regulator_input`).
    The systems analysis (``edtsim.analysis``) recomputes P_D with the run mean, known only
    at the end; the component's online value converges to it.

Thruster modes (``mode`` ∈ THRUSTER_*, BARE_THRUSTER)
    The tether's supply power S is drawn through the 97 % regulator (PWM boost, §2.7.4)
    from the source ``thruster_source``: ``external`` (default; the solar array / primary
    source, excluded from the thruster mass by FLAG E4 and only accounted here) or
    ``battery``.  The bus delivers nothing (the load of mixed mode is carried by the solar
    array in sunlight, FLAG K5).

IDLE
    Nothing flows; the battery holds its charge.

Battery (Ag-Fe, §2.7.1): capacity ``battery_capacity`` (J), integrated exactly over each
step with the inputs held, stored energy clipped to [0, capacity].  Energy offered to a full
battery is *spilled* (the regulator sheds it), energy asked from an empty one is *unserved*
(the bus then receives only η_reg P).  FLAG E1: ``battery_model = "literal"`` (default,
lossless, eq. 137 as printed) or ``"eta_b"`` (charge efficiency η_b = ``battery_efficiency``).

Energy conservation (checked by a property test), all cumulative outputs in J::

    load_energy + external_energy = delivered_energy + supply_energy + regulator_loss_energy
                                    + battery_loss_energy + energy_spilled + (battery_energy − E0)

Compiled step: where the kernel ``power`` is built (``components/kernels/power.pyx``,
:class:`components.kernels.power.Regulator`), one call does the step's arithmetic and writes
the outputs, with the same floating-point operations in the same order as
:meth:`Power._step_pure`, which stays the reference (``tests/test_kernel_power.py`` compares
them bit for bit); the pure step runs with ``EDTSIM_KERNELS=0``, without the build, and for the
cases the kernel declines (see :meth:`Power._step`).

Default capacity: 72 MJ = 20 kWh (400 kg of Ag-Fe).  In the thesis baseline (20 km × 2 mm,
1 A contactor, maximum power, one day at 10 s) the per-orbit deficit of FLAG E2 is 10.5 MJ
(2.9 kWh), but the simulated stored energy swings over 32 MJ in the day (−25 MJ … +7 MJ about
its start with the online level; 26 MJ even with the run-mean level, through the diurnal
variation of the field): 20 kWh at an initial state of charge of 0.5 keeps that run off the
bounds.  The capacity used for *sizing* is the analysis's E2 per-orbit deficit, not this
parameter.
"""

from __future__ import annotations

from typing import ClassVar

from components import kernels
from components.contract import NS_PER_S, Component, FieldProblem, Kind, choice, inp, out, par
from components.models.battery import (
    AG_FE_EFFICIENCY,
    AG_FE_SPECIFIC_ENERGY,
    BATTERY_MODELS,
    REGULATOR_EFFICIENCY,
    battery_mass,
    battery_step,
    leveled_regulator_input,
)
from components.modes import GENERATOR_MODES, THRUSTER_MODES, Mode

_MODE_CHOICES = tuple(int(m) for m in Mode)

#: the compiled step (components/kernels/power.pyx), or None: the pure path
_K = kernels.load("power")


class Power(Component):
    """Regulator (97 %) and Ag-Fe battery (50 Wh/kg, 90 %) of the tether bus (eq. 137, FLAGs E1–E4)."""

    name = "power"

    SIGNALS = (
        # --- parameters ---------------------------------------------------------------
        par(
            "regulator_efficiency", "1", "regulator efficiency η_reg (§2.7.4)", REGULATOR_EFFICIENCY, min=0.01, max=1.0
        ),
        par(
            "battery_efficiency",
            "1",
            "battery charge efficiency η_b, used only by battery_model = eta_b (§2.7.1, FLAG E1)",
            AG_FE_EFFICIENCY,
            min=0.01,
            max=1.0,
            flag="E1",
        ),
        par(
            "battery_specific_energy",
            "J/kg",
            "battery specific energy (Ag-Fe 50 Wh/kg = 180 kJ/kg, §2.7.1)",
            AG_FE_SPECIFIC_ENERGY,
            min=1.0,
        ),
        choice(
            "battery_model",
            "literal: lossless battery, P_D = η_reg <P> (eq. 137 as printed); eta_b: charge with η_b (FLAG E1)",
            BATTERY_MODELS,
            "literal",
            flag="E1",
        ),
        par("battery_capacity", "J", "battery capacity (default 20 kWh); must be > 0", 72.0e6, min=0.0),
        par("initial_state_of_charge", "1", "state of charge at t0", 0.5, min=0.0, max=1.0),
        par(
            "delivered_power",
            "W",
            "constant bus power P_D in generator modes; 0 = level online to η_reg × running mean of P (eq. 137)",
            0.0,
            min=0.0,
        ),
        choice(
            "thruster_source",
            "source of the thruster supply power: external (solar array/primary, FLAG E4) or battery",
            ("external", "battery"),
            flag="E4",
        ),
        # --- inputs -------------------------------------------------------------------
        inp("load_power", "W", "tether load power I² R_L at the regulator input (generator)", "tether.load_power"),
        inp("supply_power", "W", "power the tether's supply delivers (thruster), ≥ 0", "tether.supply_power"),
        inp(
            "mode",
            "",
            "operating mode (components.modes.Mode)",
            "controller.mode",
            start=int(Mode.GENERATOR_MAX_POWER),
            kind=Kind.INTEGER,
            choices=_MODE_CHOICES,
        ),
        # --- outputs (design.md) ------------------------------------------------------
        out("bus_power", "W", "power the regulator delivers to the bus now (P_D, less if the battery is empty)"),
        out("battery_power", "W", "power at the battery terminal, > 0 charging, < 0 discharging"),
        out("state_of_charge", "1", "battery energy / capacity, in [0, 1]", 0.5, min=0.0, max=1.0),
        out("battery_energy", "J", "energy stored in the battery", min=0.0),
        out("regulator_loss", "W", "power dissipated in the regulator now (1 − η_reg) × its input", min=0.0),
        out("energy_excess", "J", "∫ (P − P_D/η_reg)^+ dt so far, with the online P_D (eq. 137a)", min=0.0),
        out("energy_deficit", "J", "∫ (P_D/η_reg − P)^+ dt so far, with the online P_D (eq. 137b)", min=0.0),
        # --- further outputs ----------------------------------------------------------
        out("leveled_power", "W", "leveled bus power P_D (parameter or online eq. 137); last value outside generation"),
        out("regulator_demand", "W", "regulator input the bus needs, P_D/η_reg (battery-protection input)"),
        out("source_power", "W", "power drawn from the thruster's source, supply_power/η_reg (thruster modes)"),
        out("spilled_power", "W", "power offered to the full battery and shed now", min=0.0),
        out("unserved_power", "W", "power asked from the empty battery and not delivered now", min=0.0),
        out("load_energy", "J", "∫ load_power dt over generating time"),
        out("delivered_energy", "J", "energy delivered to the bus"),
        out("supply_energy", "J", "energy delivered to the tether's supply (thruster modes)"),
        out("external_energy", "J", "energy drawn from the external thruster source (solar array)"),
        out("regulator_loss_energy", "J", "energy dissipated in the regulator", min=0.0),
        out("battery_loss_energy", "J", "battery charge loss (battery_model = eta_b)", min=0.0),
        out("energy_spilled", "J", "energy shed because the battery was full", min=0.0),
        out("energy_unserved", "J", "energy not delivered because the battery was empty", min=0.0),
        out("battery_mass", "kg", "battery_capacity / battery_specific_energy (this component's battery)", min=0.0),
    )

    STATE_ATTRS: ClassVar[tuple[str, ...]] = (
        "_energy",
        "_gen_time_ns",
        "_level",
        "_load_energy",
        "_excess",
        "_deficit",
        "_delivered_energy",
        "_supply_energy",
        "_external_energy",
        "_reg_loss_energy",
        "_batt_loss_energy",
        "_spilled",
        "_unserved",
    )

    def _validate_parameters(self) -> list[FieldProblem]:
        problems = []
        if not self.params["battery_capacity"] > 0.0:
            problems.append(FieldProblem("battery_capacity", self.params["battery_capacity"], "must be > 0 J"))
        return problems

    def _setup(self) -> None:
        p = self.params
        self._eta = float(p["regulator_efficiency"])
        self._capacity = float(p["battery_capacity"])
        self._eta_c = float(p["battery_efficiency"]) if p["battery_model"] == "eta_b" else 1.0
        self._battery_mass = battery_mass(self._capacity, p["battery_specific_energy"])
        #: the compiled step bound to these parameters (None: the pure path), see :meth:`_step`
        self._kernel = None
        if _K is not None:
            self._kernel = _K.Regulator(
                self._eta,
                self._capacity,
                self._eta_c,
                p["delivered_power"],
                p["battery_model"],
                p["battery_efficiency"],
                p["thruster_source"] == "battery",
                self._battery_mass,
            )
        self._reset()

    def _reset(self) -> None:
        self._energy = self.params["initial_state_of_charge"] * self._capacity
        self._gen_time_ns = 0
        self._level = 0.0  # regulator-input level X = P_D/η_reg, W
        self._load_energy = 0.0
        self._excess = 0.0
        self._deficit = 0.0
        self._delivered_energy = 0.0
        self._supply_energy = 0.0
        self._external_energy = 0.0
        self._reg_loss_energy = 0.0
        self._batt_loss_energy = 0.0
        self._spilled = 0.0
        self._unserved = 0.0

    # ----------------------------------------------------------------------------------

    def _mode(self) -> Mode:
        return Mode(int(self.inputs["mode"]))

    def _target_level(self, load_power: float) -> float:
        """Regulator-input level X = P_D/η_reg for the generating time so far (eq. 137, FLAG E1)."""
        p_d = self.params["delivered_power"]
        if p_d > 0.0:
            return p_d / self._eta
        t_gen = self._gen_time_ns / NS_PER_S
        if t_gen <= 0.0:
            return load_power  # no history yet: the mean is the present value
        return leveled_regulator_input(
            self._load_energy / t_gen,
            self._excess,
            t_gen,
            self.params["battery_model"],
            self.params["battery_efficiency"],
        )

    def _initialize(self, t_ns: int) -> None:
        self._reset()
        mode = self._mode()
        if mode in GENERATOR_MODES:
            self._level = self._target_level(float(self.inputs["load_power"]))
        self._write_outputs(mode)

    def _step(self, t_ns: int, dt_ns: int) -> None:
        """The step by the compiled kernel (:class:`components.kernels.power.Regulator`, the same
        operations as :meth:`_step_pure`, bit-identical: state, then outputs), or by
        :meth:`_step_pure` when the kernel is not built or declines (a mode that is not a plain
        int of :class:`Mode`, a value that is not a plain float, a case where the pure path raises)."""
        kernel = self._kernel
        if kernel is None or not kernel.step(self.__dict__, self.inputs, self.outputs, dt_ns):
            self._step_pure(t_ns, dt_ns)

    def _step_pure(self, t_ns: int, dt_ns: int) -> None:
        """The step in Python (the reference of the kernel): battery and regulator over the step
        with the inputs held, then the outputs (:meth:`_write_outputs`)."""
        dt = dt_ns / NS_PER_S
        mode = self._mode()
        eta = self._eta
        if mode in GENERATOR_MODES:
            p = float(self.inputs["load_power"])
            self._gen_time_ns += dt_ns
            self._load_energy += p * dt
            x = self._target_level(p)
            self._level = x
            b = p - x
            if b > 0.0:
                self._excess += b * dt
            else:
                self._deficit -= b * dt
            st = battery_step(self._energy, self._capacity, b, dt, self._eta_c)
            reg_in = x * dt - st.unserved
            self._energy = st.energy
            self._batt_loss_energy += st.loss
            self._spilled += st.spilled
            self._unserved += st.unserved
            self._delivered_energy += eta * reg_in
            self._reg_loss_energy += (1.0 - eta) * reg_in
        elif mode in THRUSTER_MODES:
            s = max(float(self.inputs["supply_power"]), 0.0)
            demand = s / eta
            if self.params["thruster_source"] == "battery":
                st = battery_step(self._energy, self._capacity, -demand, dt, self._eta_c)
                self._energy = st.energy
                self._unserved += st.unserved
                served = st.discharged
            else:
                served = demand * dt
                self._external_energy += served
            self._supply_energy += eta * served
            self._reg_loss_energy += (1.0 - eta) * served
        self._write_outputs(mode)

    def _write_outputs(self, mode: Mode) -> None:
        """Instantaneous outputs at the end of the step (the cumulative ones from the state)."""
        eta = self._eta
        full = self._energy >= self._capacity
        empty = self._energy <= 0.0
        delivered = battery = reg_loss = source = spilled = unserved = 0.0
        if mode in GENERATOR_MODES:
            p = float(self.inputs["load_power"])
            x = self._level
            b = p - x
            reg_in = x
            if b > 0.0 and full:
                spilled = b
            elif b < 0.0 and empty:
                unserved = -b
                reg_in = max(p, 0.0)
            else:
                battery = b
            delivered = eta * reg_in
            reg_loss = (1.0 - eta) * reg_in
        elif mode in THRUSTER_MODES:
            source = max(float(self.inputs["supply_power"]), 0.0) / eta
            if self.params["thruster_source"] == "battery":
                if empty and source > 0.0:
                    unserved = source
                else:
                    battery = -source
                    reg_loss = (1.0 - eta) * source
            else:
                reg_loss = (1.0 - eta) * source
        o = self.outputs
        o["bus_power"] = delivered
        o["battery_power"] = battery
        o["state_of_charge"] = min(max(self._energy / self._capacity, 0.0), 1.0)
        o["battery_energy"] = self._energy
        o["regulator_loss"] = reg_loss
        o["energy_excess"] = self._excess
        o["energy_deficit"] = self._deficit
        o["leveled_power"] = eta * self._level
        o["regulator_demand"] = self._level
        o["source_power"] = source
        o["spilled_power"] = spilled
        o["unserved_power"] = unserved
        o["load_energy"] = self._load_energy
        o["delivered_energy"] = self._delivered_energy
        o["supply_energy"] = self._supply_energy
        o["external_energy"] = self._external_energy
        o["regulator_loss_energy"] = self._reg_loss_energy
        o["battery_loss_energy"] = self._batt_loss_energy
        o["energy_spilled"] = self._spilled
        o["energy_unserved"] = self._unserved
        o["battery_mass"] = self._battery_mass
