"""Compiled kernel of the power component's step (:meth:`components.power.Power._step_pure`).

One call of :meth:`Regulator.step` does what the pure path does in Python: the regulator and
battery update of the macro step — in a generator mode the online leveled regulator input
X = P_D/η_reg (eq. 137, FLAG E1: :meth:`~components.power.Power._target_level`,
:func:`components.models.battery.leveled_regulator_input`), the excess / deficit integrals
(eq. 137a,b), the exact battery step (:func:`components.models.battery.battery_step`) and the
energy sums; in a thruster mode the supply drawn through the regulator from the external
source or the battery (FLAG E4); nothing in IDLE — then the outputs at the end of the step
(:meth:`~components.power.Power._write_outputs`).

Bit-identical to the pure path: the same floating-point operations in the same order (Cython
keeps Python's parenthesisation; the build uses ``-ffp-contract=off``), Python's ``min`` /
``max`` written as the comparisons CPython makes (``max(a, b)`` is ``b if b > a else a``), the
integer nanoseconds divided as Python divides two ints (exactly, as doubles, below 2**53; by
Python itself above).  The hidden state is read from and written back to the component's
attributes (its ``__dict__``), so ``get_state`` / ``set_state`` see the same state.

:meth:`Regulator.step` declines (returns False and changes nothing; the caller runs the pure
path, with its own result or error) for a mode that is not an exact ``int`` of
:class:`components.modes.Mode`, a state or input value that is not an exact ``float`` (the
generating time not an ``int``), a step of more than 2**53 ns, a battery model other than the
two, and the division by zero the pure battery step would raise.
"""

cdef double NS_PER_S = 1.0e9
cdef long long EXACT_NS = 9007199254740992  # 2**53: int → double is exact up to here

cdef int IDLE = 0
cdef int GENERATOR = 1
cdef int THRUSTER = 2
cdef int UNKNOWN = -1

cdef int LITERAL = 0
cdef int ETA_B = 1

# the component's hidden state (Power.STATE_ATTRS) and the outputs it writes
cdef str S_ENERGY = "_energy"
cdef str S_GEN_TIME = "_gen_time_ns"
cdef str S_LEVEL = "_level"
cdef str S_LOAD = "_load_energy"
cdef str S_EXCESS = "_excess"
cdef str S_DEFICIT = "_deficit"
cdef str S_DELIVERED = "_delivered_energy"
cdef str S_SUPPLY = "_supply_energy"
cdef str S_EXTERNAL = "_external_energy"
cdef str S_REG_LOSS = "_reg_loss_energy"
cdef str S_BATT_LOSS = "_batt_loss_energy"
cdef str S_SPILLED = "_spilled"
cdef str S_UNSERVED = "_unserved"


cdef struct State:
    double energy, level, load_energy, excess, deficit, delivered, supply, external
    double reg_loss, batt_loss, spilled, unserved


cdef struct Cell:  # the fields of battery.BatteryStep that the component uses
    double energy, discharged, loss, spilled, unserved


cdef inline double py_max(double a, double b):
    """Python's ``max(a, b)`` of two floats (the first of equals, NaN as CPython orders it)."""
    return b if b > a else a


cdef inline double py_min(double a, double b):
    """Python's ``min(a, b)`` of two floats."""
    return b if b < a else a


cdef inline bint battery_step(double energy, double capacity, double p, double dt, double eta_c, Cell* c):
    """:func:`components.models.battery.battery_step`; False where it divides by zero (it raises)."""
    cdef double e0 = py_min(py_max(energy, 0.0), capacity)
    cdef double room, rate, tau, stored, demand, e1
    if dt <= 0.0 or p == 0.0:
        c.energy = e0
        c.discharged = 0.0
        c.loss = 0.0
        c.spilled = 0.0
        c.unserved = 0.0
        return True
    if p > 0.0:
        room = capacity - e0
        rate = eta_c * p
        if rate * dt <= room:
            tau = dt
        elif rate == 0.0:
            return False
        else:
            tau = room / rate
        stored = rate * tau
        e1 = capacity if tau < dt else e0 + stored
        c.energy = e1
        c.discharged = 0.0
        c.loss = p * tau - stored
        c.spilled = p * (dt - tau)
        c.unserved = 0.0
        return True
    demand = -p
    if demand * dt <= e0:
        tau = dt
    elif demand == 0.0:
        return False
    else:
        tau = e0 / demand
    c.discharged = demand * tau
    c.energy = 0.0 if tau < dt else e0 - c.discharged
    c.loss = 0.0
    c.spilled = 0.0
    c.unserved = demand * (dt - tau)
    return True


cdef inline bint get_float(dict d, str key, double* value):
    """``value`` ← d[key] when it is an exact float; False otherwise."""
    cdef object v = d.get(key)
    if type(v) is not float:
        return False
    value[0] = <double>v
    return True


cdef int mode_kind(object mode):
    """GENERATOR / THRUSTER / IDLE for an exact int of components.modes.Mode, else UNKNOWN."""
    cdef long m
    if type(mode) is not int:
        return UNKNOWN
    try:
        m = mode
    except OverflowError:
        return UNKNOWN
    if m == 1 or m == 2 or m == 8:  # GENERATOR_MAX_POWER, GENERATOR_LIMITED, GENERATOR_FIXED_LOAD
        return GENERATOR
    if 3 <= m <= 7:  # THRUSTER_CURRENT … BARE_THRUSTER
        return THRUSTER
    if m == 0:
        return IDLE
    return UNKNOWN


cdef class Regulator:
    """The step of one :class:`components.power.Power`, bound to its parameters.

    ``eta`` η_reg, ``capacity`` C (J), ``eta_c`` the charge efficiency of the battery step (η_b
    for battery_model = eta_b, else 1), ``delivered_power`` P_D (0: level online),
    ``battery_model`` and ``battery_efficiency`` as the parameters of the same names,
    ``from_battery`` thruster_source = battery, ``battery_mass`` the constant output.
    """

    cdef double eta, capacity, eta_c, delivered_power, battery_efficiency
    cdef object battery_mass  # the output's float, written as it is
    cdef int model
    cdef bint from_battery

    def __init__(
        self,
        double eta,
        double capacity,
        double eta_c,
        double delivered_power,
        str battery_model,
        double battery_efficiency,
        bint from_battery,
        double battery_mass,
    ):
        self.eta = eta
        self.capacity = capacity
        self.eta_c = eta_c
        self.delivered_power = delivered_power
        self.model = LITERAL if battery_model == "literal" else ETA_B if battery_model == "eta_b" else UNKNOWN
        self.battery_efficiency = battery_efficiency
        self.from_battery = from_battery
        self.battery_mass = float(battery_mass)

    def step(self, dict state, dict inputs, dict outputs, object dt_ns):
        """Advance ``state`` (the component's ``__dict__``) over ``dt_ns`` with ``inputs`` held and
        write ``outputs``; True when done, False when declined (nothing changed)."""
        cdef State s
        cdef Cell c
        cdef int kind = mode_kind(inputs.get("mode"))
        cdef long long dt_int, gen = 0
        cdef double dt, eta, p = 0.0, x = 0.0, b, t_gen, reg_in, supply = 0.0, demand, served
        cdef object gen_obj = None
        if kind == UNKNOWN or type(dt_ns) is not int:
            return False
        try:
            dt_int = dt_ns
        except OverflowError:
            return False
        if not 0 < dt_int <= EXACT_NS:
            return False
        if not (
            get_float(state, S_ENERGY, &s.energy)
            and get_float(state, S_LEVEL, &s.level)
            and get_float(state, S_LOAD, &s.load_energy)
            and get_float(state, S_EXCESS, &s.excess)
            and get_float(state, S_DEFICIT, &s.deficit)
            and get_float(state, S_DELIVERED, &s.delivered)
            and get_float(state, S_SUPPLY, &s.supply)
            and get_float(state, S_EXTERNAL, &s.external)
            and get_float(state, S_REG_LOSS, &s.reg_loss)
            and get_float(state, S_BATT_LOSS, &s.batt_loss)
            and get_float(state, S_SPILLED, &s.spilled)
            and get_float(state, S_UNSERVED, &s.unserved)
        ):
            return False
        dt = <double>dt_int / NS_PER_S
        eta = self.eta
        if kind == GENERATOR:
            if not get_float(inputs, "load_power", &p):
                return False
            gen_obj = state.get(S_GEN_TIME)
            if type(gen_obj) is not int:
                return False
            gen_obj = gen_obj + dt_ns  # Python's int sum: exact at any size
            s.load_energy += p * dt
            # _target_level, with the generating time and load energy of this step
            if self.delivered_power > 0.0:
                x = self.delivered_power / eta
            else:
                try:
                    gen = gen_obj
                except OverflowError:
                    gen = EXACT_NS + 1
                if -EXACT_NS <= gen <= EXACT_NS:
                    t_gen = <double>gen / NS_PER_S
                else:
                    t_gen = gen_obj / 1000000000  # Python's correctly rounded int / int
                if t_gen <= 0.0:
                    x = p
                elif self.model == LITERAL:
                    x = s.load_energy / t_gen
                elif self.model == ETA_B:
                    x = s.load_energy / t_gen - (1.0 - self.battery_efficiency) * s.excess / t_gen
                else:
                    return False
            s.level = x
            b = p - x
            if b > 0.0:
                s.excess += b * dt
            else:
                s.deficit -= b * dt
            if not battery_step(s.energy, self.capacity, b, dt, self.eta_c, &c):
                return False
            reg_in = x * dt - c.unserved
            s.energy = c.energy
            s.batt_loss += c.loss
            s.spilled += c.spilled
            s.unserved += c.unserved
            s.delivered += eta * reg_in
            s.reg_loss += (1.0 - eta) * reg_in
        elif kind == THRUSTER:
            if not get_float(inputs, "supply_power", &supply):
                return False
            demand = py_max(supply, 0.0) / eta
            if self.from_battery:
                if not battery_step(s.energy, self.capacity, -demand, dt, self.eta_c, &c):
                    return False
                s.energy = c.energy
                s.unserved += c.unserved
                served = c.discharged
            else:
                served = demand * dt
                s.external += served
            s.supply += eta * served
            s.reg_loss += (1.0 - eta) * served
        # --- the state back (what the branch changed) -------------------------------------
        if kind == GENERATOR:
            state[S_GEN_TIME] = gen_obj
            state[S_LOAD] = s.load_energy
            state[S_LEVEL] = s.level
            state[S_EXCESS] = s.excess
            state[S_DEFICIT] = s.deficit
            state[S_ENERGY] = s.energy
            state[S_BATT_LOSS] = s.batt_loss
            state[S_SPILLED] = s.spilled
            state[S_UNSERVED] = s.unserved
            state[S_DELIVERED] = s.delivered
            state[S_REG_LOSS] = s.reg_loss
        elif kind == THRUSTER:
            state[S_ENERGY] = s.energy
            state[S_UNSERVED] = s.unserved
            state[S_EXTERNAL] = s.external
            state[S_SUPPLY] = s.supply
            state[S_REG_LOSS] = s.reg_loss
        self.write_outputs(&s, kind, p, supply, state, outputs)
        return True

    cdef int write_outputs(self, const State* s, int kind, double p, double supply, dict state, dict o):
        """Power._write_outputs: the instantaneous outputs, the cumulative ones from the state
        (the state's own float objects, as the pure path writes them)."""
        cdef double eta = self.eta
        cdef bint full = s.energy >= self.capacity
        cdef bint empty = s.energy <= 0.0
        cdef double delivered = 0.0, battery = 0.0, reg_loss = 0.0, source = 0.0
        cdef double spilled = 0.0, unserved = 0.0, x, b, reg_in
        if kind == GENERATOR:
            x = s.level
            b = p - x
            reg_in = x
            if b > 0.0 and full:
                spilled = b
            elif b < 0.0 and empty:
                unserved = -b
                reg_in = py_max(p, 0.0)
            else:
                battery = b
            delivered = eta * reg_in
            reg_loss = (1.0 - eta) * reg_in
        elif kind == THRUSTER:
            source = py_max(supply, 0.0) / eta
            if self.from_battery:
                if empty and source > 0.0:
                    unserved = source
                else:
                    battery = -source
                    reg_loss = (1.0 - eta) * source
            else:
                reg_loss = (1.0 - eta) * source
        o["bus_power"] = delivered
        o["battery_power"] = battery
        o["state_of_charge"] = py_min(py_max(s.energy / self.capacity, 0.0), 1.0)
        o["battery_energy"] = state[S_ENERGY]
        o["regulator_loss"] = reg_loss
        o["energy_excess"] = state[S_EXCESS]
        o["energy_deficit"] = state[S_DEFICIT]
        o["leveled_power"] = eta * s.level
        o["regulator_demand"] = state[S_LEVEL]
        o["source_power"] = source
        o["spilled_power"] = spilled
        o["unserved_power"] = unserved
        o["load_energy"] = state[S_LOAD]
        o["delivered_energy"] = state[S_DELIVERED]
        o["supply_energy"] = state[S_SUPPLY]
        o["external_energy"] = state[S_EXTERNAL]
        o["regulator_loss_energy"] = state[S_REG_LOSS]
        o["battery_loss_energy"] = state[S_BATT_LOSS]
        o["energy_spilled"] = state[S_SPILLED]
        o["energy_unserved"] = state[S_UNSERVED]
        o["battery_mass"] = self.battery_mass
        return 0
