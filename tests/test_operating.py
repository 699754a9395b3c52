"""Operating-point solvers (eqs 4a–4d, 140–141b; model-notes §1, §3, §14)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from components.constants import E_CHARGE, K_B, M_E, OMEGA_EARTH_SIDEREAL
from components.models import bare
from components.models import operating as op
from components.models.cathode import CathodeModel, IdealCathode
from components.models.conductor import Conductor
from components.models.contactor import ContactorAnode
from components.models.impedance import radiation_impedance

# Fig. 21a reconstruction conditions (model-notes §3)
J, B, V_IND, R_T, L = 5e-3, 3e-5, 4500.0, 99.0, 20e3
N_E = J / (E_CHARGE * math.sqrt(K_B * 1500.0 / (2 * math.pi * M_E)))
Z_I = radiation_impedance(N_E, "fit_3m").value
CATHODE = CathodeModel(N_E, 5.0)


def circuit(ion=1.0, f=1.0, v_ind=V_IND, r=R_T, z=Z_I, b=B, j=J):
    return op.ContactorCircuit(v_ind, r, z, ContactorAnode(ion, b, j, 40.0, f), CATHODE, L)


# --------------------------------------------------------------------------------------
# Fig. 21a reconstruction (model-notes §3)
# --------------------------------------------------------------------------------------


def test_fig21a_full_ionization_1A():
    p = op.generator_max_power(circuit(1.0, 1.0))
    assert p.has_operating_point and p.flags == 0
    assert p.load_power == pytest.approx(27.3e3, rel=2e-3)
    assert p.current == pytest.approx(8.1, abs=0.01)
    assert p.anode_drop == pytest.approx(279.0, abs=1.0)
    assert 2 * p.cloud_radius == pytest.approx(30.0, abs=0.2)
    assert p.p_max_available == p.load_power


def test_fig21a_full_ionization_2A():
    assert op.generator_max_power(circuit(2.0, 1.0)).load_power == pytest.approx(39.1e3, rel=2e-3)


def test_fig21a_half_ionized():
    c = circuit(1.0, 0.5)
    p = op.generator_max_power(c)
    assert p.load_power == pytest.approx(30.9e3, rel=2e-3)
    assert p.current == pytest.approx(9.66, abs=0.01)
    assert p.anode_drop == pytest.approx(290.0, abs=1.0)
    assert p.alpha_bar == pytest.approx(0.030, abs=5e-4)
    assert c.anode.ionized_neutral_fraction(p.current) == pytest.approx(0.26, abs=0.005)


def test_fig21a_quarter_ionized_does_not_quite_reach_2A():
    p_025 = op.generator_max_power(circuit(1.0, 0.25)).load_power
    p_2a = op.generator_max_power(circuit(2.0, 1.0)).load_power
    assert p_025 == pytest.approx(38.6e3, rel=2e-3)
    assert p_025 < p_2a
    f_star = brentq(lambda f: op.generator_max_power(circuit(1.0, f)).load_power - p_2a, 0.1, 0.9, xtol=1e-6)
    assert f_star == pytest.approx(0.24, abs=0.005)


def test_eq141b_optimality_condition():
    """At maximum power R_L = dV_loss/dI = 8 (I − I_i)^7/D^8 + kT_e/(eI) + R_T + Z_I (FLAG C3)."""
    c = circuit(1.0, 1.0)
    p = op.generator_max_power(c)
    d = c.anode.denominator
    i = p.current
    r_l_141b = 8 * (i - 1.0) ** 7 / d**8 + 5.0 / i + R_T + Z_I
    assert p.load_resistance == pytest.approx(r_l_141b, rel=1e-6)
    assert p.load_resistance == pytest.approx(c.optimal_load_resistance(i), rel=1e-6)


def test_no_operating_point():
    p = op.generator_max_power(circuit(1.0, 1.0, v_ind=50.0))
    assert not p.has_operating_point
    assert p.current == 0.0 and p.load_power == 0.0
    assert p.flags & op.FLAG_NO_OPERATING_POINT


# --------------------------------------------------------------------------------------
# Energy balance and I–V properties (hypothesis)
# --------------------------------------------------------------------------------------

circuits = st.builds(
    circuit,
    ion=st.floats(0.1, 3.0),
    f=st.sampled_from([1.0, 0.99999, 0.5, 0.25]),
    v_ind=st.floats(500.0, 8000.0),
    r=st.floats(0.0, 300.0),
    z=st.floats(0.0, 300.0),
    b=st.floats(1.5e-5, 5e-5),
    j=st.floats(5e-4, 1e-2),
)


@settings(max_examples=60, deadline=None)
@given(c=circuits, x=st.floats(0.0, 1.0))
def test_generator_energy_balance(c, x):
    """V_ind I = P_load + I (ΔV_A + ΔV_C + I Z_I + I R_T)."""
    opt = op.generator_max_power(c)
    if not opt.has_operating_point:
        return
    i = c.ion_current + x * (opt.current - c.ion_current)
    p = c.generator_point(i)
    losses = i * (p.anode_drop + p.cathode_drop) + i * p.impedance_drop + i * p.resistive_drop
    assert c.induced_voltage * i == pytest.approx(p.load_power + losses, rel=1e-9, abs=1e-9)
    assert p.ohmic_heat == pytest.approx(i * p.resistive_drop, rel=1e-12, abs=1e-12)
    assert p.efficiency == pytest.approx(p.load_power / (c.induced_voltage * i), rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(c=circuits, i=st.floats(0.0, 30.0))
def test_thruster_energy_balance(c, i):
    """V_PS I = V_ind I + I (ΔV_A + ΔV_C + I Z_I + I R_T)."""
    current = c.ion_current + i
    p = c.thruster_point(current)
    losses = current * (p.anode_drop + p.cathode_drop + p.impedance_drop + p.resistive_drop)
    assert p.supply_power == pytest.approx(c.induced_voltage * current + losses, rel=1e-9)
    assert p.efficiency == pytest.approx(c.induced_voltage / p.supply_voltage, rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(c=circuits)
def test_generator_power_unimodal_and_maximum(c):
    opt = op.generator_max_power(c)
    if not opt.has_operating_point:
        assert c.load_power(c.ion_current) <= 0.0
        return
    hi = c.upper_current(c.induced_voltage)
    n = 400
    grid = [c.ion_current + (hi - c.ion_current) * k / n for k in range(n + 1)]
    pw = [c.load_power(i) for i in grid]
    diffs = [b - a for a, b in zip(pw, pw[1:])]
    changes = sum(1 for a, b in zip(diffs, diffs[1:]) if a > 0 >= b or a >= 0 > b)
    assert changes <= 1
    assert opt.load_power >= max(pw) * (1 - 1e-9)
    assert c.ion_current <= opt.current <= hi


@settings(max_examples=40, deadline=None)
@given(c=circuits, i=st.floats(0.0, 40.0), di=st.floats(1e-6, 10.0))
def test_supply_voltage_monotone(c, i, di):
    lo = c.ion_current + i
    assert c.supply_voltage(lo + di) > c.supply_voltage(lo)
    assert (lo + di) * c.supply_voltage(lo + di) > lo * c.supply_voltage(lo)


# --------------------------------------------------------------------------------------
# Generator at a power target and the limited-generator control law (§14.2)
# --------------------------------------------------------------------------------------


def test_generator_at_power_high_efficiency_side():
    c = circuit(1.0, 0.99999)
    opt = op.generator_max_power(c)
    p = op.generator_at_power(c, 20e3, opt)
    assert p.load_power == pytest.approx(20e3, rel=1e-10)
    assert p.current < opt.current
    assert p.efficiency > opt.efficiency
    assert p.flags & op.FLAG_POWER_LIMITED
    assert p.p_max_available == pytest.approx(opt.load_power)
    # above P_max: the maximum-power point
    assert op.generator_at_power(c, 40e3).load_power == pytest.approx(opt.load_power)


def test_generator_at_power_clipped_to_ion_current():
    c = circuit(1.0, 1.0)
    p = op.generator_at_power(c, 100.0)
    assert p.current == 1.0
    assert p.flags & op.FLAG_ION_CURRENT_CLIPPED
    assert p.load_power > 100.0


def test_limited_generator_control_law():
    def circuit_for(ion):
        return circuit(ion, 0.99999)

    # P_max(1 A) = 27.3 kW > UL: clip to UL
    p = op.limited_generator(circuit_for, 1.0, 2.0, 20e3, 19.5e3)
    assert p.load_power == pytest.approx(20e3, rel=1e-9) and p.ion_current == 1.0
    # LL ≤ P_max ≤ UL: maximum power
    p = op.limited_generator(circuit_for, 1.0, 2.0, 30e3, 25e3)
    assert p.load_power == pytest.approx(op.generator_max_power(circuit_for(1.0)).load_power)
    assert not p.flags & (op.FLAG_POWER_LIMITED | op.FLAG_ION_CURRENT_RAISED)
    # P_max < LL: smallest sufficient I_ia0 on the 0.1 A grid, at maximum power clipped to UL (FLAG K2)
    p = op.limited_generator(circuit_for, 1.0, 3.0, 40e3, 33e3)
    assert p.flags & op.FLAG_ION_CURRENT_RAISED
    assert p.load_power >= 33e3
    assert op.generator_max_power(circuit_for(p.ion_current - 0.1)).load_power < 33e3
    assert round(p.ion_current, 9) == round(p.ion_current, 1)
    assert p.p_max_available == pytest.approx(op.generator_max_power(circuit_for(1.0)).load_power)
    assert p.current >= p.ion_current
    # the cap is reached first
    p = op.limited_generator(circuit_for, 1.0, 1.5, 60e3, 50e3)
    assert p.ion_current == 1.5 and p.flags & op.FLAG_ION_CURRENT_AT_CAP
    # a cap that is not on the grid is used itself
    p = op.limited_generator(circuit_for, 1.0, 1.55, 60e3, 50e3)
    assert p.ion_current == 1.55
    # no lower limit (0): no ramp
    p = op.limited_generator(circuit_for, 1.0, 3.0, 60e3, 0.0)
    assert p.ion_current == 1.0 and not p.flags & op.FLAG_ION_CURRENT_RAISED


# --------------------------------------------------------------------------------------
# Thrusters (§14.3)
# --------------------------------------------------------------------------------------


def test_thruster_constant_current():
    c = circuit(1.0, 0.99999)
    p = op.thruster_at_current(c, 10.0)
    assert p.current == 10.0 and not p.generator
    assert p.supply_voltage == pytest.approx(V_IND + c.loss_voltage(10.0), rel=1e-14)
    clipped = op.thruster_at_current(c, 0.5)
    assert clipped.current == 1.0 and clipped.flags & op.FLAG_ION_CURRENT_CLIPPED
    off = op.thruster_at_current(c, 0.0)
    assert off.current == 0.0 and off.flags & op.FLAG_THRUSTER_OFF and off.has_operating_point


def test_thruster_constant_voltage():
    c = circuit(1.0, 0.99999)
    p = op.thruster_at_voltage(c, 6000.0)
    assert p.supply_voltage == pytest.approx(6000.0, rel=1e-11)
    assert p.current > 1.0
    v_min = c.supply_voltage(1.0)
    off = op.thruster_at_voltage(c, v_min - 1.0)
    assert off.current == 0.0 and off.supply_power == 0.0 and off.flags & op.FLAG_THRUSTER_OFF
    at_min = op.thruster_at_voltage(c, v_min)
    assert at_min.current == pytest.approx(1.0, abs=1e-9)


def test_thruster_constant_power():
    c = circuit(1.0, 0.99999)
    p = op.thruster_at_power(c, 50e3)
    assert p.supply_power == pytest.approx(50e3, rel=1e-11)
    low = op.thruster_at_power(c, 100.0)
    assert low.current == 1.0 and low.flags & op.FLAG_ION_CURRENT_CLIPPED
    assert op.thruster_at_power(c, 0.0).flags & op.FLAG_THRUSTER_OFF


def test_thruster_constant_thrust_flag_k4():
    c = circuit(1.0, 0.99999)
    b_perp = 2.5e-5
    p = op.thruster_at_thrust(c, 3.0, b_perp)
    assert p.current == pytest.approx(3.0 / (L * b_perp), rel=1e-14)
    assert p.current_integral * b_perp == pytest.approx(3.0, rel=1e-14)
    assert not op.thruster_at_thrust(c, 3.0, 0.0).has_operating_point


# --------------------------------------------------------------------------------------
# Geometry: induced voltage and force directions (eqs 2b, 124)
# --------------------------------------------------------------------------------------

R0 = 6678137.0
V0 = 7725.8


def test_induced_voltage_and_force_directions():
    g = op.tether_geometry((R0, 0, 0), (0, V0, 0), (0, 0, B), L)
    assert g.emf == pytest.approx(V0 * B * L, rel=1e-14)  # v × B points up: current flows up
    f_gen = g.force(10.0 * L, generator=True)
    assert g.along_track(f_gen) == pytest.approx(-10.0 * L * B, rel=1e-14)  # drag
    f_thr = g.force(10.0 * L, generator=False)
    assert g.along_track(f_thr) == pytest.approx(10.0 * L * B, rel=1e-14)  # thrust
    # retrograde orbit: the EMF reverses, the generator force still opposes the motion
    gr = op.tether_geometry((R0, 0, 0), (0, -V0, 0), (0, 0, B), L)
    assert gr.emf < 0 and gr.induced_voltage == pytest.approx(g.induced_voltage)
    assert gr.along_track(gr.force(1.0, True)) < 0


def test_corotating_option():
    gi = op.tether_geometry((R0, 0, 0), (0, V0, 0), (0, 0, B), L, "inertial")
    gc = op.tether_geometry((R0, 0, 0), (0, V0, 0), (0, 0, B), L, "corotating", OMEGA_EARTH_SIDEREAL)
    assert gc.induced_voltage / gi.induced_voltage == pytest.approx(1 - OMEGA_EARTH_SIDEREAL * R0 / V0, rel=1e-12)
    with pytest.raises(ValueError, match="velocity_frame"):
        op.tether_geometry((R0, 0, 0), (0, V0, 0), (0, 0, B), L, "plasma")


def test_b_perp():
    g = op.tether_geometry((R0, 0, 0), (0, V0, 0), (B, 0, B), L)
    assert g.b_perp == pytest.approx(B, rel=1e-14)
    assert g.b_magnitude == pytest.approx(B * math.sqrt(2), rel=1e-14)


def test_decode_validity():
    assert op.decode_validity(op.FLAG_ALPHA_BAR | op.FLAG_THRUSTER_OFF) == ["alpha_bar_over_limit", "thruster_off"]
    assert op.SEVERE_FLAGS & op.FLAG_ALPHA_BAR
    assert not op.SEVERE_FLAGS & op.FLAG_NO_OPERATING_POINT


# --------------------------------------------------------------------------------------
# Bare tether wiring (components.models.bare; model-notes §5.2 reference)
# --------------------------------------------------------------------------------------


def _bare_inputs(n_e=5e11, v_ind=4500.0):
    cond = Conductor()
    scales = bare.bare_scales(n_e, v_ind / L, cond.conductivity(200.0), cond.area, cond.diameter)
    return scales, CathodeModel(n_e), radiation_impedance(n_e).value


def test_bare_generator_wiring_reference():
    """Maximum power, 2 mm, 200 K, n = 5e11, V_ind = 4500 V: 28.5 kW, 15.4 A, η = 0.48, 7.1 km (§5.2)."""
    scales, cat, z = _bare_inputs()
    p = op.bare_generator_point(induced_voltage=4500.0, length=L, scales=scales, cathode=cat, impedance=z)
    assert p.load_power == pytest.approx(28.5e3, rel=5e-3)
    assert p.current == pytest.approx(15.4, abs=0.1)
    assert p.efficiency == pytest.approx(0.48, abs=0.01)
    assert p.collecting_length == pytest.approx(7.1e3, rel=0.01)
    assert p.anode_current == 0.0 and p.p_max_available == p.load_power
    lim = op.bare_generator_point(
        induced_voltage=4500.0, length=L, scales=scales, cathode=cat, impedance=z, power_upper=20e3
    )
    assert lim.load_power == pytest.approx(20e3, rel=1e-9)
    assert lim.current < p.current and lim.flags & op.FLAG_POWER_LIMITED
    assert lim.p_max_available == pytest.approx(p.load_power)


def test_bare_contactor_wiring():
    scales, cat, z = _bare_inputs()
    anode = ContactorAnode(0.1, B, J, 40.0, 0.99999)
    p = op.bare_generator_point(
        induced_voltage=4500.0, length=L, scales=scales, cathode=cat, impedance=z, contactor=anode
    )
    assert p.has_operating_point
    assert anode.drop(p.anode_current) == pytest.approx(p.anode_drop, rel=1e-6)
    assert p.cloud_radius == pytest.approx(anode.cloud_radius(p.anode_current))
    assert p.ion_current == 0.1


def _night_bare_contactor(n_e=5e10):
    """Bare + tip contactor at night density: P_max(I_ia0 = 1 A) = 13.5 kW < LL = 19.5 kW (§14.2 step 3)."""
    scales, cat, z = _bare_inputs(n_e)
    j = n_e * E_CHARGE * math.sqrt(K_B * 1500.0 / (2 * math.pi * M_E))  # eq. 10e at 1500 K

    def anode(ion):
        return ContactorAnode(ion, B, j, 40.0, 0.99999)

    kw = dict(induced_voltage=4500.0, length=L, scales=scales, cathode=cat, impedance=z)

    def p_max(ion):  # maximum power at a fixed I_ia0, independently of the ramp
        return op.bare_generator_point(contactor=anode(ion), **kw).load_power

    return kw, anode, p_max


def test_ion_current_ramp_grid_and_cap():
    """The ramp on a synthetic P_max(I_ia0) = 10 kW/A · I_ia0: grid cmd + k·step, cap the last candidate."""

    def max_power_at(ion):
        return op.OperatingPoint(current=ion, ion_current=ion, load_power=10e3 * ion), ion

    opt, ion, flags, p_avail = op.ion_current_ramp(max_power_at, 1.0, 3.0, 25e3, 0.1)
    assert ion == pytest.approx(2.5, abs=1e-12) and opt.load_power >= 25e3 > 10e3 * (ion - 0.1)
    assert flags == op.FLAG_ION_CURRENT_RAISED and p_avail == 10e3
    opt, ion, flags, _ = op.ion_current_ramp(max_power_at, 1.0, 1.25, 25e3, 0.1)  # cap off the grid, too low
    assert ion == 1.25 and flags == op.FLAG_ION_CURRENT_RAISED | op.FLAG_ION_CURRENT_AT_CAP
    for cap, lower in ((1.0, 25e3), (3.0, 0.0), (3.0, 5e3)):  # cap = command, no LL, P_max ≥ LL: no ramp
        opt, ion, flags, _ = op.ion_current_ramp(max_power_at, 1.0, cap, lower, 0.1)
        assert ion == 1.0 and flags == 0


def test_bare_contactor_limited_raises_ion_current():
    """Bare + 1 A contactor below LL: smallest sufficient I_ia0 on the 0.1 A grid, at P_max clipped to UL (K1, K2)."""
    kw, anode, p_max = _night_bare_contactor()
    p_cmd = p_max(1.0)
    assert p_cmd == pytest.approx(13.48e3, rel=1e-3)
    for upper, lower in ((20e3, 19.5e3), (40e3, 19.5e3), (40e3, 25e3)):
        p = op.bare_generator_point(
            contactor=anode(1.0), power_upper=upper, power_lower=lower, ion_current_cap=3.0, **kw
        )
        ion = p.ion_current
        assert ion > 1.0 and round(ion, 9) == round(ion, 1)
        assert p_max(ion) >= lower > p_max(ion - 0.1)
        assert p.load_power == pytest.approx(min(upper, p_max(ion)), rel=1e-9)
        assert p.flags & op.FLAG_ION_CURRENT_RAISED and not p.flags & op.FLAG_ION_CURRENT_AT_CAP
        assert bool(p.flags & op.FLAG_POWER_LIMITED) == (p_max(ion) > upper)
        assert p.p_max_available == pytest.approx(p_cmd, rel=1e-12)  # at the commanded I_ia0
        assert p.anode_current > ion and p.cloud_radius == pytest.approx(anode(ion).cloud_radius(p.anode_current))
    # the cap is reached first: the cap is used, P_max still below LL
    p = op.bare_generator_point(contactor=anode(1.0), power_upper=20e3, power_lower=19.5e3, ion_current_cap=1.5, **kw)
    assert p.ion_current == 1.5 and p.flags & op.FLAG_ION_CURRENT_AT_CAP
    assert p.load_power == pytest.approx(p_max(1.5), rel=1e-12) and p.load_power < 19.5e3


def test_bare_contactor_fixed_ion_current_has_upper_limit_only():
    """§14.2 step 5: cap = command (the poor 0.1 A contactor), LL = 0 or no contactor: no ramp."""
    kw, anode, p_max = _night_bare_contactor()
    for ion, cap, lower in ((1.0, 1.0, 19.5e3), (0.1, 0.1, 19.5e3), (1.0, 3.0, 0.0)):
        p = op.bare_generator_point(
            contactor=anode(ion), power_upper=20e3, power_lower=lower, ion_current_cap=cap, **kw
        )
        assert p.ion_current == ion and not p.flags & op.FLAG_ION_CURRENT_RAISED
        assert p.load_power == pytest.approx(p_max(ion), rel=1e-12) and p.load_power < 19.5e3
    bare_only = op.bare_generator_point(power_upper=20e3, power_lower=19.5e3, ion_current_cap=3.0, **kw)
    assert bare_only.ion_current == 0.0 and bare_only.flags == op.bare_generator_point(**kw).flags


def test_bare_thruster_wiring_reference():
    """Fig. 5a conditions, L_b = 2 km: I = 2.55 A, F = 1.24 N, V_BAT = 4275 V (model-notes §5.4)."""
    scales, cat, z = _bare_inputs(5e11, 4000.0)
    kw = dict(induced_voltage=4000.0, length=L, scales=scales, cathode=cat, impedance=z, b_perp=4000.0 / L / 7725.0)
    p = op.bare_thruster_point(bare_length=2000.0, **kw)
    assert p.current == pytest.approx(2.55, abs=0.02)
    assert p.supply_voltage == pytest.approx(4275.0, rel=5e-3)
    assert not p.generator and p.supply_power == pytest.approx(p.current * p.supply_voltage)
    capped = op.bare_thruster_point(bare_length=2000.0, thrust_cap=0.5 * p.current_integral * kw["b_perp"], **kw)
    assert capped.flags & op.FLAG_THRUST_LIMITED
    assert capped.effective_length < L


# --------------------------------------------------------------------------------------
# The solvers' fast paths agree bit for bit with the plain formulas
# --------------------------------------------------------------------------------------

#: (f, V_ind, I_ia0) → (I, P, converged, evaluations) of the maximum-power search, as the
#: first Brent loop (written with ``abs``, before the loss closures) found them: the loop and
#: the closures must reproduce them bit for bit
CIRCUIT_MAXIMA = {
    (1.0, 600.0, 0.1): (1.0761765322947257, 460.1264866109348, True, 18),
    (1.0, 600.0, 1.0): (2.7950055912699003, 798.7936105592361, True, 13),
    (1.0, 600.0, 3.0): (3.0000000061626655, 794.5619587685989, True, 43),
    (1.0, 2500.0, 0.1): (1.3308297634462238, 2806.466825185396, True, 14),
    (1.0, 2500.0, 1.0): (7.22675365693885, 11838.823122210522, True, 26),
    (1.0, 2500.0, 3.0): (12.060879418066609, 15017.146974603309, True, 20),
    (1.0, 9000.0, 0.1): (1.5627159369733152, 12355.415857768088, True, 15),
    (1.0, 9000.0, 1.0): (8.985390666738455, 65981.96223205111, True, 15),
    (1.0, 9000.0, 3.0): (20.271309705780865, 130768.03774296542, True, 15),
    (0.99999, 600.0, 0.1): (1.0761767835324803, 460.12656197669327, True, 14),
    (0.99999, 600.0, 1.0): (2.7950055947312773, 798.7936106320017, True, 25),
    (0.99999, 600.0, 3.0): (3.0000000061626655, 794.5619587685989, True, 43),
    (0.99999, 2500.0, 0.1): (1.3308301710248054, 2806.4675582424898, True, 12),
    (0.99999, 2500.0, 1.0): (7.226763787916691, 11838.83267357396, True, 17),
    (0.99999, 2500.0, 3.0): (12.060882811594146, 15017.14773543859, True, 18),
    (0.99999, 9000.0, 0.1): (1.5627165092391233, 12355.419868516457, True, 15),
    (0.99999, 9000.0, 1.0): (8.985408635504848, 65982.06937968874, True, 17),
    (0.99999, 9000.0, 3.0): (20.271393636884035, 130768.40094156879, True, 17),
    (0.5, 600.0, 0.1): (1.1013425144518916, 467.7153800050101, True, 12),
    (0.5, 600.0, 1.0): (2.7951419146027114, 798.7990958868819, True, 11),
    (0.5, 600.0, 3.0): (3.0000000061626655, 794.5619587685989, True, 43),
    (0.5, 2500.0, 0.1): (1.372406205988987, 2881.0243643335048, True, 21),
    (0.5, 2500.0, 1.0): (8.29233584278922, 12771.415325645494, True, 19),
    (0.5, 2500.0, 3.0): (12.198183255825858, 15047.51073522474, True, 11),
    (0.5, 9000.0, 0.1): (1.6213923350699053, 12765.163733181262, True, 18),
    (0.5, 9000.0, 1.0): (11.044581408549407, 77877.33871170437, True, 18),
    (0.5, 9000.0, 3.0): (30.504004137552712, 168086.877802453, True, 15),
}

#: (f, a, b, maximum with the default tolerances, maximum with xtol = 0, rtol = 1e-14), the same
PLAIN_MAXIMA = [
    (
        lambda x: -((x - 0.3) ** 2),
        -2.0,
        2.0,
        (0.30000000000000004, -3.0814879110195774e-33, True),
        (0.30000000000000004, -3.0814879110195774e-33, True),
    ),
    (lambda x: -abs(x + 1.25), -3.0, 0.5, (-1.25, -0.0, True), (-1.25, -0.0, True)),
    (math.sin, 0.0, 3.0, (1.5707963187299254, 1.0, True), (1.5707963267969152, 1.0, True)),
    (
        lambda x: x,
        0.0,
        1.0,
        (0.9999999983991109, 0.9999999983991109, True),
        (0.999999999999984, 0.999999999999984, True),
    ),
    (
        lambda x: -x,
        -1.0,
        1.0,
        (-0.9999999979367042, 0.9999999979367042, True),
        (-0.9999999999999801, 0.9999999999999801, True),
    ),
    (lambda x: 1.0, 0.0, 1.0, (0.9999999983991109, 1.0, True), (0.999999999999984, 1.0, True)),
    (
        lambda x: -((x - 1e-7) ** 4),
        -1.0,
        1.0,
        (1.0023517349838193e-07, -3.0588171653586126e-39, True),
        (9.999999999999917e-08, -4.533650906165222e-85, True),
    ),
]


class _TabledCathode:
    """A cathode that is neither model: the circuit calls its ``drop``."""

    def drop(self, current):
        return 3.0 * math.sqrt(current)


@pytest.mark.parametrize(
    "cathode",
    [CATHODE, CathodeModel(N_E * 1e3, 5.0), IdealCathode(), _TabledCathode()],
    ids=["eq82", "guard", "ideal", "other"],
)
@pytest.mark.parametrize("f", [1.0, 0.99999, 0.5, 0.1])
def test_loss_and_power_functions_are_the_plain_formulas_bit_for_bit(cathode, f):
    """``loss_function``/``power_function`` (one closure each, the solvers' inner loop) give exactly
    ΔV_A(I) + ΔV_C(I) + I (Z_I + R_T) and I (V_ind − V_loss(I)) written with the model objects."""
    anode = ContactorAnode(1.0, B, J, 40.0, f)
    c = op.ContactorCircuit(V_IND, R_T, Z_I, anode, cathode, L)
    for i in (0.5, 1.0, 1.0 + 1e-9, 1.5, 3.0, 7.7, 12.0, 40.0, CATHODE.reference_current):
        loss = anode.drop(i) + cathode.drop(i) + i * (R_T + Z_I)
        assert c.loss_voltage(i) == loss
        assert c.load_power(i) == i * (V_IND - loss)
        assert c.supply_voltage(i) == V_IND + loss


@pytest.mark.parametrize("key", sorted(CIRCUIT_MAXIMA))
def test_maximize_scalar_follows_the_first_brent_loop_exactly(key):
    """The solver's Brent loop (``abs`` written as comparisons) on the circuits' P(I) closure
    visits as many points and returns the same bits as the first implementation."""
    f, v_ind, ion = key
    c = circuit(ion, f, v_ind=v_ind)
    n = [0]

    def counted(x):
        n[0] += 1
        return c.power_function(x)

    x, p, ok = op.maximize_scalar(counted, ion, c.upper_current(v_ind), xtol=1e-9 * max(1.0, ion))
    assert (x, p, ok, n[0]) == CIRCUIT_MAXIMA[key]


@pytest.mark.parametrize("fn, a, b, default, tight", PLAIN_MAXIMA)
def test_maximize_scalar_on_plain_functions_as_first_written(fn, a, b, default, tight):
    """Boundary maxima, a flat function (q = 0 in the parabolic step) and a kink, bit for bit."""
    assert op.maximize_scalar(fn, a, b) == default
    assert op.maximize_scalar(fn, a, b, xtol=0.0, rtol=1e-14) == tight
