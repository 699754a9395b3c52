"""Bare-tether OML models (components/models/bare.py; model-notes §5, thesis §2.3.3, eqs 62–80).

Reference values are model-notes §5 (rounded; tolerances 2–3 %).  Independent checks: the closed
form of the OML quadrature through the Gauss hypergeometric function, scipy's adaptive quadrature,
and a direct numerical integration (solve_ivp) of the OML boundary-value problem eqs 62–63/74 with
the energy balance of the whole circuit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.optimize import minimize_scalar
from scipy.special import hyp2f1

from components.constants import E_CHARGE, M_E, MU_EARTH, R_EARTH
from components.contract import ParameterError
from components.models.bare import (
    BareScales,
    bare_generator,
    bare_generator_at_power,
    bare_generator_max_power,
    bare_scales,
    bare_thruster,
    oml_current_integral,
    oml_length,
    solid_wire_length_scale,
    thruster_bare_potential,
)

# --------------------------------------------------------------------------------------
# Conditions of the model-notes reference values (stated there, restated here on purpose)
# --------------------------------------------------------------------------------------

D_WIRE = 2e-3
AREA = math.pi * D_WIRE**2 / 4.0
V_E = math.sqrt(2.0 * 5.0 * E_CHARGE / M_E)  # FLAG C1: 5 eV electrons
#: circular speed at 300 km; B⊥ = vB/v reproduces the thrust references (F = B⊥ ∫I dy)
V_ORBIT = math.sqrt(MU_EARTH / (R_EARTH + 300e3))


def conductivity(temperature: float) -> float:
    """σ = 1/ρ_e(T), eq 85a."""
    return 1.0 / ((-0.1497 + 3.8885e-3 * temperature + 2.3237e-5 * temperature**2) * 1e-8)


def cathode(n_e: float):
    """ΔV_C = 5 ln(I/(e v_e 4π a0² n)), a0 = 5 cm, clipped at ≥ 0 (eqs 82–83, FLAG C1)."""
    i0 = E_CHARGE * V_E * 4.0 * math.pi * 0.05**2 * n_e
    return lambda current: max(0.0, 5.0 * math.log(current / i0)) if current > 0 else 0.0


def impedance_113a(n_e: float) -> float:
    x = n_e / 1e6 / 1e6
    return 0.055 - 0.168 * x**-1.2 + 0.911 / x


def conditions(n_e: float, v_ind: float, length: float = 20e3, temperature: float = 200.0, diameter: float = D_WIRE):
    area = math.pi * diameter**2 / 4.0
    sc = bare_scales(n_e, v_ind / length, conductivity(temperature), area, diameter)
    return dict(
        induced_voltage=v_ind,
        length=length,
        scales=sc,
        cathode_drop=cathode(n_e),
        impedance=impedance_113a(n_e),
    )


def xi_exact(a: float, c: float) -> float:
    """∫_0^a dϕ/sqrt(c + ϕ^(3/2)) = (a/√c) 2F1(1/2, 2/3; 5/3; −a^(3/2)/c) (Euler integral); 4 a^(1/4) at c = 0."""
    if c == 0.0:
        return 4.0 * a**0.25
    return a / math.sqrt(c) * hyp2f1(0.5, 2.0 / 3.0, 5.0 / 3.0, -(a**1.5) / c)


def j_exact(a: float, c: float) -> float:
    """∫_0^a sqrt(c + ϕ^(3/2)) dϕ = a √c 2F1(−1/2, 2/3; 5/3; −a^(3/2)/c); (4/7) a^(7/4) at c = 0."""
    if c == 0.0:
        return 4.0 / 7.0 * a**1.75
    return a * math.sqrt(c) * hyp2f1(-0.5, 2.0 / 3.0, 5.0 / 3.0, -(a**1.5) / c)


# --------------------------------------------------------------------------------------
# Scales (eq 65, FLAG B1)
# --------------------------------------------------------------------------------------


def test_scales_reference_values():
    sc = bare_scales(5e11, 0.2, 6.42e7, AREA, D_WIRE)
    assert sc.length == pytest.approx(7973.0, rel=1e-3)
    assert sc.current == pytest.approx(40.34, rel=1e-3)
    assert sc.voltage == pytest.approx(1595.0, rel=1e-3)
    assert sc.motional_field == pytest.approx(0.2, rel=1e-12)


def test_hollow_form_reduces_to_65a_for_a_solid_wire():
    for n_e, vb, sigma, d in [(5e11, 0.2, 6.42e7, 2e-3), (1e10, 0.05, 3.5e7, 1e-3), (3e12, 0.3, 9e7, 5e-3)]:
        area = math.pi * d * d / 4.0
        assert bare_scales(n_e, vb, sigma, area, d).length == pytest.approx(
            solid_wire_length_scale(n_e, vb, sigma, area), rel=1e-12
        )


def test_hollow_tether_collects_more():
    """FLAG B1: at constant A a larger outer diameter shortens L* as d^(-2/3) (I* is unchanged)."""
    solid = bare_scales(5e11, 0.2, 6.42e7, AREA, D_WIRE)
    hollow = bare_scales(5e11, 0.2, 6.42e7, AREA, 3.0 * D_WIRE)
    assert hollow.length / solid.length == pytest.approx(3.0 ** (-2.0 / 3.0), rel=1e-12)
    assert hollow.current == solid.current
    base = conditions(5e11, 4500.0)
    sigma = conductivity(200.0)
    hollow = bare_scales(5e11, 4500.0 / 20e3, sigma, AREA, 3.0 * D_WIRE)
    p_solid = bare_generator_max_power(**base)
    p_hollow = bare_generator_max_power(**{**base, "scales": hollow})
    assert p_hollow.load_power > p_solid.load_power


@pytest.mark.parametrize(
    "args, field",
    [
        ((-5e11, 0.2, 6.4e7, AREA, D_WIRE), "n_e"),
        ((5e11, 0.0, 6.4e7, AREA, D_WIRE), "motional_field"),
        ((5e11, 0.2, float("nan"), AREA, D_WIRE), "conductivity"),
        ((5e11, 0.2, 6.4e7, AREA, 1e-3), "diameter"),
    ],
)
def test_scales_reject_bad_input(args, field):
    with pytest.raises(ParameterError, match=field):
        bare_scales(*args)


# --------------------------------------------------------------------------------------
# The quadrature (eqs 68, 73a, 75a) against closed forms and adaptive quadrature
# --------------------------------------------------------------------------------------


def test_quadrature_matches_hypergeometric_closed_form():
    worst_xi = worst_j = 0.0
    for a in [1e-6, 1e-3, 0.1, 0.5, 0.68, 0.9, 0.999, 1.0, 3.0, 50.0, 2000.0]:
        for c in [0.0, 1e-14, 1e-8, 1e-4, 0.01, 0.3, 1.0, 4.0]:
            if a == 0.0 and c == 0.0:
                continue
            worst_xi = max(worst_xi, abs(oml_length(a, c) / xi_exact(a, c) - 1.0))
            worst_j = max(worst_j, abs(oml_current_integral(a, c) / j_exact(a, c) - 1.0))
    assert worst_xi < 1e-9
    assert worst_j < 1e-11


def test_quadrature_limits():
    # ϕ_A = 1, pure bare: ∫_0^1 ϕ^(-3/4) dϕ = 4 (the singular integrand of §5.2 step 1)
    assert oml_length(1.0, 0.0) == pytest.approx(4.0, rel=1e-14)
    # small ϕ_A: ξ_B ≈ ϕ_A (potential falls with unit slope)
    assert oml_length(1e-8, 1.0) == pytest.approx(1e-8, rel=1e-9)
    ref, _ = quad(lambda p: 1.0 / math.sqrt(0.2 + p**1.5), 0.0, 0.7, epsabs=0, epsrel=1e-13)
    assert oml_length(0.7, 0.2) == pytest.approx(ref, rel=1e-10)


def test_thruster_potential_inverts_the_quadrature():
    xi_b = np.array([1e-7, 1e-3, 0.019, 0.021, 0.25, 1.0, 2.5083, 8.0, 31.0, 45.0])
    phi_b = thruster_bare_potential(xi_b)
    back = np.array([xi_exact(p, 1.0) for p in phi_b])
    np.testing.assert_allclose(back, xi_b, rtol=1e-9)
    assert thruster_bare_potential(0.0)[0] == 0.0


# --------------------------------------------------------------------------------------
# Direct integration of the OML boundary-value problem (independent of eqs 67–79)
# --------------------------------------------------------------------------------------


def _integrate_generator(phi_a: float, i_a: float, xi_c: float):
    """Eqs 62–63 normalised: dϕ/dξ = i − 1, di/dξ = (3/4) ϕ^(1/2) (ϕ > 0), from the tip to ϕ = 0.

    Returns ξ_B, i_L and, over the whole tether (i = i_L on B–C), ∫i dξ, ∫i² dξ and ∫ϕ di."""

    def rhs(_x, y):
        phi, i = y[0], y[1]
        di = 0.75 * math.sqrt(max(phi, 0.0))
        return [i - 1.0, di, i, i * i, phi * di]

    def hit_zero(_x, y):
        return y[0]

    hit_zero.terminal = True
    hit_zero.direction = -1
    sol = solve_ivp(rhs, (0.0, xi_c), [phi_a, i_a, 0.0, 0.0, 0.0], events=hit_zero, rtol=1e-12, atol=1e-14)
    assert sol.status == 1, "the potential must reach zero before the cathode end"
    xi_b = float(sol.t_events[0][0])
    _, i_l, s1, s2, s3 = sol.y_events[0][0]
    rest = xi_c - xi_b
    return xi_b, i_l, s1 + i_l * rest, s2 + i_l * i_l * rest, s3


@pytest.mark.parametrize("n_e, v_ind, phi_a", [(5e11, 4500.0, 0.68), (1e11, 3000.0, 0.43), (2e12, 2000.0, 0.95)])
def test_generator_against_direct_integration(n_e, v_ind, phi_a):
    kw = conditions(n_e, v_ind)
    sc: BareScales = kw["scales"]
    pt = bare_generator(phi_a, **kw)
    assert pt.valid, pt.reason
    xi_c = kw["length"] / sc.length
    xi_b, i_l, s1, s2, s3 = _integrate_generator(phi_a, 0.0, xi_c)
    assert pt.collecting_length == pytest.approx(xi_b * sc.length, rel=1e-8)
    assert pt.current == pytest.approx(i_l * sc.current, rel=1e-8)
    assert pt.current_length_integral == pytest.approx(s1 * sc.current * sc.length, rel=1e-8)
    assert pt.ohmic_heat == pytest.approx(s2 * sc.current * sc.voltage, rel=1e-8)
    # circuit energy balance: vB∫I dy = P_load + I(ΔV_C + I Z_I) + Q_ohm + ∫φ dI (sheath loss of collected electrons)
    mech = sc.motional_field * pt.current_length_integral
    losses = pt.load_power + pt.current * (pt.cathode_drop + pt.impedance_drop) + pt.ohmic_heat
    assert mech == pytest.approx(losses + s3 * sc.current * sc.voltage, rel=1e-8)
    assert pt.efficiency == pytest.approx(pt.load_power / mech, rel=1e-12)  # eq 72
    # eq 71: the load voltage closes the circuit over the negative part B–C
    v_bc = sc.voltage * (xi_c - xi_b) * (1.0 - i_l)
    assert pt.load_voltage == pytest.approx(v_bc - pt.cathode_drop - pt.impedance_drop, rel=1e-8)
    assert pt.load_resistance == pytest.approx(pt.load_voltage / pt.current, rel=1e-12)
    assert pt.tip_potential == pytest.approx(phi_a * sc.voltage, rel=1e-12)


def test_generator_with_tip_contactor_against_direct_integration():
    """§5.3, eqs 73a,b: I_A = I_ia0 + D φ_A^(1/8) (eq 24 inverted) at the tip, dϕ/dξ(0) = i_A − 1 (66c)."""
    kw = conditions(5e11, 4500.0)
    sc: BareScales = kw["scales"]

    def contactor(phi_volts: float) -> float:
        return 1.0 + 1.5 * phi_volts**0.125

    phi_a = 0.5
    pt = bare_generator(phi_a, contactor_current=contactor, **kw)
    assert pt.valid, pt.reason
    i_a = contactor(phi_a * sc.voltage) / sc.current
    assert pt.anode_current == pytest.approx(contactor(phi_a * sc.voltage), rel=1e-12)
    xi_c = kw["length"] / sc.length
    xi_b, i_l, s1, s2, s3 = _integrate_generator(phi_a, i_a, xi_c)
    assert pt.collecting_length == pytest.approx(xi_b * sc.length, rel=1e-8)
    assert pt.current == pytest.approx(i_l * sc.current, rel=1e-8)  # FLAG B2: includes I_A
    assert pt.current_length_integral == pytest.approx(s1 * sc.current * sc.length, rel=1e-8)
    assert pt.ohmic_heat == pytest.approx(s2 * sc.current * sc.voltage, rel=1e-8)
    mech = sc.motional_field * pt.current_length_integral
    losses = pt.load_power + pt.current * (pt.cathode_drop + pt.impedance_drop) + pt.ohmic_heat
    anode = pt.anode_current * pt.tip_potential  # contactor drop × contactor current
    assert mech == pytest.approx(losses + anode + s3 * sc.current * sc.voltage, rel=1e-8)
    # the contactor adds current at the same tip potential
    assert pt.current > bare_generator(phi_a, **kw).current


def _integrate_thruster(xi_b: float):
    """Eq 74 normalised: dϕ/dξ = 1 + i, di/dξ = (3/4) ϕ^(1/2), ϕ(0) = 0, i(0) = 0, over the bare part."""

    def rhs(_x, y):
        phi, i = y[0], y[1]
        di = 0.75 * math.sqrt(max(phi, 0.0))
        return [1.0 + i, di, i, i * i, phi * di]

    sol = solve_ivp(rhs, (0.0, xi_b), [0.0, 0.0, 0.0, 0.0, 0.0], rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize("bare_length", [500.0, 2000.0, 9000.0, 20000.0])
def test_thruster_against_direct_integration(bare_length):
    kw = conditions(5e11, 4000.0)
    sc: BareScales = kw["scales"]
    b_perp = sc.motional_field / V_ORBIT
    pt = bare_thruster(bare_length=bare_length, magnetic_field_perp=b_perp, **kw)
    assert pt.valid
    xi_b = bare_length / sc.length
    xi_ins = (kw["length"] - bare_length) / sc.length
    phi_b, i_l, s1, s2, s3 = _integrate_thruster(xi_b)
    assert pt.current == pytest.approx(i_l * sc.current, rel=1e-8)
    assert pt.current_length_integral == pytest.approx((s1 + i_l * xi_ins) * sc.current * sc.length, rel=1e-8)
    assert pt.ohmic_heat == pytest.approx((s2 + i_l * i_l * xi_ins) * sc.current * sc.voltage, rel=1e-8)
    # eq 79b (FLAG B3) and the energy balance of the supply
    assert pt.supply_voltage == pytest.approx(
        sc.voltage * (phi_b + (1.0 + i_l) * xi_ins) + pt.cathode_drop + pt.impedance_drop, rel=1e-8
    )
    mech = sc.motional_field * pt.current_length_integral
    losses = pt.current * (pt.cathode_drop + pt.impedance_drop) + pt.ohmic_heat + s3 * sc.current * sc.voltage
    assert pt.supply_power == pytest.approx(mech + losses, rel=1e-8)
    assert pt.efficiency == pytest.approx(mech / pt.supply_power, rel=1e-12)
    assert pt.collecting_length == bare_length and pt.effective_length == kw["length"]


def test_fully_bare_thruster_satisfies_eq_78():
    """B ≡ C at φ_A = 0: ε_MIN = [i_L(2 + i_L)]^(2/3) + ϕ_C + ϕ_I (eq 78, i.e. eq 76 with 75b)."""
    kw = conditions(5e11, 4000.0)
    sc: BareScales = kw["scales"]
    pt = bare_thruster(bare_length=kw["length"], magnetic_field_perp=1e-5, **kw)
    i_l = pt.current / sc.current
    eps = (i_l * (2.0 + i_l)) ** (2.0 / 3.0) + (pt.cathode_drop + pt.impedance_drop) / sc.voltage
    assert pt.supply_voltage / sc.voltage == pytest.approx(eps, rel=1e-10)


# --------------------------------------------------------------------------------------
# Reference values (model-notes §5.2 and §5.4)
# --------------------------------------------------------------------------------------


def test_generator_max_power_reference_5e11():
    kw = conditions(5e11, 4500.0)
    pt = bare_generator_max_power(**kw)
    assert pt.valid, pt.reason
    assert pt.load_power == pytest.approx(28.5e3, rel=0.02)
    assert pt.current == pytest.approx(15.4, rel=0.02)
    assert pt.efficiency == pytest.approx(0.48, rel=0.02)
    assert pt.collecting_length == pytest.approx(7.1e3, rel=0.02)
    assert pt.tip_potential / kw["scales"].voltage == pytest.approx(0.68, rel=0.02)
    assert pt.supply_power == 0.0 and pt.anode_current == 0.0 and pt.effective_length == kw["length"]


def test_generator_max_power_reference_1e11():
    pt = bare_generator_max_power(**conditions(1e11, 3000.0))
    assert pt.valid, pt.reason
    assert pt.collecting_length == pytest.approx(10.1e3, rel=0.02)


@pytest.mark.parametrize("n_e, v_ind, length", [(5e11, 4500.0, 20e3), (1e11, 3000.0, 20e3), (2e12, 1500.0, 8e3)])
def test_max_power_is_the_maximum(n_e, v_ind, length):
    """Against scipy's bounded Brent minimiser of −P(ϕ_A) on (0, 1)."""
    kw = conditions(n_e, v_ind, length)
    best = bare_generator_max_power(**kw)
    res = minimize_scalar(
        lambda a: -bare_generator(a, **kw).load_power, bounds=(1e-9, 1.0), method="bounded", options={"xatol": 1e-10}
    )
    assert best.load_power >= -res.fun * (1.0 - 1e-10)
    assert best.tip_potential / kw["scales"].voltage == pytest.approx(res.x, rel=1e-5)


def test_thruster_reference_partly_insulated():
    kw = conditions(5e11, 4000.0)
    b_perp = kw["scales"].motional_field / V_ORBIT  # 2.589e-5 T
    assert b_perp == pytest.approx(2.589e-5, rel=1e-3)
    pt = bare_thruster(bare_length=2e3, magnetic_field_perp=b_perp, **kw)
    assert pt.valid and pt.tip_potential == 0.0 and pt.load_power == 0.0
    assert pt.current == pytest.approx(2.55, rel=0.01)
    assert b_perp * pt.current_length_integral == pytest.approx(1.24, rel=0.01)
    assert pt.supply_voltage == pytest.approx(4275.0, rel=0.005)
    assert pt.supply_power == pytest.approx(10.9e3, rel=0.01)
    assert pt.efficiency == pytest.approx(0.88, rel=0.01)


def test_thruster_reference_fully_bare():
    kw = conditions(5e11, 4000.0)
    b_perp = kw["scales"].motional_field / V_ORBIT
    pt = bare_thruster(bare_length=20e3, magnetic_field_perp=b_perp, **kw)
    assert pt.current == pytest.approx(95.4, rel=0.01)
    assert b_perp * pt.current_length_integral == pytest.approx(18.6, rel=0.01)
    assert pt.supply_power == pytest.approx(0.74e6, rel=0.01)
    assert pt.efficiency == pytest.approx(0.19, rel=0.03)


# --------------------------------------------------------------------------------------
# Thrust cap (§5.7.2): 100 m shortening from the tip
# --------------------------------------------------------------------------------------


def _brute_force_cap(kw, bare_length, b_perp, cap, step=100.0):
    """The thesis procedure literally: shorten L and L_b by one step at a time until F <= cap."""
    vb = kw["scales"].motional_field
    k = 0
    while True:
        length = kw["length"] - k * step
        lb = bare_length - k * step
        if lb <= 0:
            return k, 0.0
        pt = bare_thruster(
            **{**kw, "length": length, "induced_voltage": vb * length}, bare_length=lb, magnetic_field_perp=b_perp
        )
        f = b_perp * pt.current_length_integral
        if f <= cap:
            return k, f
        k += 1


@pytest.mark.parametrize("bare_length, cap", [(2e3, 1.0), (2e3, 0.3), (20e3, 5.0), (20e3, 1.0), (7e3, 2.0)])
def test_thrust_cap_matches_the_stepwise_procedure(bare_length, cap):
    kw = conditions(5e11, 4000.0)
    b_perp = kw["scales"].motional_field / V_ORBIT
    pt = bare_thruster(bare_length=bare_length, magnetic_field_perp=b_perp, thrust_cap=cap, **kw)
    assert pt.valid, pt.reason
    thrust = b_perp * pt.current_length_integral
    k, f_brute = _brute_force_cap(kw, bare_length, b_perp, cap)
    assert k >= 1
    assert thrust <= cap
    assert pt.effective_length == pytest.approx(kw["length"] - 100.0 * k, abs=1e-9)
    assert pt.collecting_length == pytest.approx(bare_length - 100.0 * k, abs=1e-9)
    assert thrust == pytest.approx(f_brute, rel=1e-12)
    # within one step: one step less shortening exceeds the cap
    longer = pt.effective_length + 100.0
    prev = bare_thruster(
        **{**kw, "length": longer, "induced_voltage": kw["scales"].motional_field * longer},
        bare_length=pt.collecting_length + 100.0,
        magnetic_field_perp=b_perp,
    )
    assert b_perp * prev.current_length_integral > cap
    # V_ind = vB L_eff: the insulated part still carries the full EMF per metre
    assert pt.supply_voltage < bare_thruster(bare_length=bare_length, magnetic_field_perp=b_perp, **kw).supply_voltage


def test_thrust_cap_not_active_below_cap():
    kw = conditions(5e11, 4000.0)
    b_perp = kw["scales"].motional_field / V_ORBIT
    free = bare_thruster(bare_length=2e3, magnetic_field_perp=b_perp, **kw)
    capped = bare_thruster(bare_length=2e3, magnetic_field_perp=b_perp, thrust_cap=1.3, **kw)
    assert capped == free


def test_thrust_cap_that_uses_up_the_bare_length():
    kw = conditions(5e11, 4000.0)
    b_perp = kw["scales"].motional_field / V_ORBIT
    pt = bare_thruster(bare_length=250.0, magnetic_field_perp=b_perp, thrust_cap=1e-9, **kw)
    assert not pt.valid and "bare length" in pt.reason
    assert pt.current == 0.0 and pt.supply_power == 0.0 and pt.load_resistance == 0.0


# --------------------------------------------------------------------------------------
# At-power root (§5.2 step 4, §14.2): the high-efficiency side
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("fraction", [0.05, 0.5, 0.9, 0.999])
def test_at_power_root_high_efficiency_side(fraction):
    kw = conditions(5e11, 4500.0)
    best = bare_generator_max_power(**kw)
    target = fraction * best.load_power
    pt = bare_generator_at_power(target, **kw)
    assert pt.valid, pt.reason
    assert pt.load_power == pytest.approx(target, rel=1e-6)
    assert pt.tip_potential < best.tip_potential
    assert pt.current < best.current
    assert pt.efficiency > best.efficiency


def test_at_power_above_maximum_returns_maximum():
    kw = conditions(1e11, 3000.0)
    best = bare_generator_max_power(**kw)
    assert bare_generator_at_power(2.0 * best.load_power, **kw) == best
    zero = bare_generator_at_power(0.0, **kw)
    assert not zero.valid and zero.current == 0.0
    with pytest.raises(ParameterError, match="power"):
        bare_generator_at_power(-1.0, **kw)


# --------------------------------------------------------------------------------------
# N tethers, invalid points and input errors
# --------------------------------------------------------------------------------------


def test_n_tethers_scale_without_drops():
    kw = {**conditions(5e11, 4500.0), "impedance": 0.0, "cathode_drop": lambda current: 0.0}
    one = bare_generator(0.6, **kw)
    three = bare_generator(0.6, n_tethers=3, **kw)
    assert three.current == pytest.approx(3 * one.current, rel=1e-14)
    assert three.load_power == pytest.approx(3 * one.load_power, rel=1e-14)
    assert three.load_voltage == pytest.approx(one.load_voltage, rel=1e-14)
    assert three.current_length_integral == pytest.approx(3 * one.current_length_integral, rel=1e-14)
    assert three.ohmic_heat == pytest.approx(3 * one.ohmic_heat, rel=1e-14)


def test_n_tethers_drops_at_total_or_per_tether_current():
    kw = conditions(5e11, 4500.0)
    total = bare_generator(0.6, n_tethers=2, **kw)
    per = bare_generator(0.6, n_tethers=2, drops_at="per_tether", **kw)
    assert total.current == per.current
    assert total.cathode_drop == pytest.approx(kw["cathode_drop"](total.current), rel=1e-14)
    assert per.cathode_drop == pytest.approx(kw["cathode_drop"](total.current / 2), rel=1e-14)
    assert total.impedance_drop == pytest.approx(2.0 * per.impedance_drop, rel=1e-14)


def test_shared_or_separate_tip_contactor():
    kw = conditions(5e11, 4500.0)
    shared = bare_generator(0.5, n_tethers=2, contactor_current=lambda phi: 4.0, **kw)
    separate = bare_generator(0.5, n_tethers=2, contactor_current=lambda phi: 2.0, shared_contactor=False, **kw)
    assert shared.anode_current == pytest.approx(4.0, rel=1e-14)
    assert separate.anode_current == pytest.approx(4.0, rel=1e-14)
    assert shared.current == pytest.approx(separate.current, rel=1e-14)


def test_invalid_generator_points():
    kw = conditions(5e11, 4500.0)
    beyond = bare_generator(1.2, **kw)
    assert not beyond.valid and "no zero-potential point" in beyond.reason
    assert beyond.current == 0.0 and beyond.load_resistance == 0.0
    assert not bare_generator(0.0, **kw).valid
    # ξ_B ≥ ξ_C: a short tether whose zero-potential point would lie below its end
    short = conditions(5e11, 450.0, length=2e3)
    assert "xi_B >= xi_C" in bare_generator(0.9, **short).reason
    # drops larger than the EMF everywhere: no operating point at all
    dead = {**kw, "cathode_drop": lambda current: 5000.0}
    none = bare_generator_max_power(**dead)
    assert not none.valid and none.current == 0.0 and "no tip potential" in none.reason
    assert not bare_generator_at_power(1.0, **dead).valid
    # a contactor delivering more than I* at any tip potential
    huge = bare_generator_max_power(contactor_current=lambda phi: 1e3, **kw)
    assert not huge.valid and "i_A >= 1" in huge.reason


def test_contactor_limit_caps_the_search():
    """With a strong contactor (1 − i_A)² = ϕ_A^(3/2) is reached below ϕ_A = 1; the search stays feasible."""
    kw = conditions(5e11, 4500.0)
    i_star = kw["scales"].current
    pt = bare_generator_max_power(contactor_current=lambda phi: 0.5 * i_star, **kw)
    assert pt.valid, pt.reason
    phi_a = pt.tip_potential / kw["scales"].voltage
    assert phi_a**1.5 <= 0.25 * (1.0 + 1e-9)


def test_input_errors_name_the_field():
    kw = conditions(5e11, 4500.0)
    with pytest.raises(ParameterError, match="induced_voltage"):
        bare_generator(0.5, **{**kw, "induced_voltage": 3000.0})  # inconsistent with the scales' vB
    with pytest.raises(ParameterError, match="n_tethers"):
        bare_generator(0.5, n_tethers=0, **kw)
    with pytest.raises(ParameterError, match="impedance"):
        bare_generator(0.5, **{**kw, "impedance": -1.0})
    with pytest.raises(ParameterError, match="tip_potential_norm"):
        bare_generator(-0.1, **kw)
    with pytest.raises(ParameterError, match="drops_at"):
        bare_generator_max_power(drops_at="both", **kw)
    with pytest.raises(ParameterError, match="cathode_drop"):
        bare_generator(0.5, **{**kw, "cathode_drop": lambda current: float("nan")})
    kt = conditions(5e11, 4000.0)
    with pytest.raises(ParameterError, match="bare_length"):
        bare_thruster(bare_length=25e3, magnetic_field_perp=2.6e-5, **kt)
    with pytest.raises(ParameterError, match="thrust_cap"):
        bare_thruster(bare_length=2e3, magnetic_field_perp=2.6e-5, thrust_cap=0.0, **kt)
    with pytest.raises(ParameterError, match="shorten_step"):
        bare_thruster(bare_length=2e3, magnetic_field_perp=2.6e-5, thrust_cap=1.0, shorten_step=-5.0, **kt)


# --------------------------------------------------------------------------------------
# Property tests
# --------------------------------------------------------------------------------------

environments = st.fixed_dictionaries(
    {
        "n_e": st.floats(1e10, 3e12),
        "v_ind": st.floats(300.0, 6000.0),
        "length": st.floats(2e3, 40e3),
        "temperature": st.floats(150.0, 400.0),
        "diameter": st.floats(1e-3, 4e-3),
    }
)
PROPS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@PROPS
@given(env=environments, a1=st.floats(1e-4, 1.0), a2=st.floats(1e-4, 1.0))
def test_generator_current_monotone_in_tip_potential(env, a1, a2):
    kw = conditions(**env)
    lo, hi = sorted((a1, a2))
    p_lo, p_hi = bare_generator(lo, **kw), bare_generator(hi, **kw)
    if p_lo.valid and p_hi.valid:
        assert p_lo.current <= p_hi.current
        assert p_lo.collecting_length <= p_hi.collecting_length


@PROPS
@given(env=environments, a=st.floats(1e-4, 1.0))
def test_generator_point_invariants(env, a):
    kw = conditions(**env)
    pt = bare_generator(a, **kw)
    if not pt.valid:
        assert pt.current == 0.0 and pt.load_power == 0.0 and pt.reason
        return
    assert 0.0 <= pt.efficiency <= 1.0
    assert pt.current_length_integral <= pt.current * kw["length"] * (1.0 + 1e-12)
    assert pt.ohmic_heat >= 0.0
    assert pt.load_power > 0.0 and pt.collecting_length < kw["length"]
    # a contactor that delivers nothing changes nothing
    assert bare_generator(a, contactor_current=lambda phi: 0.0, **kw) == pt


@PROPS
@given(env=environments)
def test_max_power_invariants(env):
    kw = conditions(**env)
    best = bare_generator_max_power(**kw)
    assert best == bare_generator_max_power(contactor_current=lambda phi: 0.0, **kw)
    if not best.valid:
        return
    assert 0.0 <= best.efficiency <= 1.0
    assert best.ohmic_heat >= 0.0
    assert best.current_length_integral <= best.current * kw["length"] * (1.0 + 1e-12)
    a = best.tip_potential / kw["scales"].voltage
    for da in (-1e-3, 1e-3):
        near = bare_generator(min(max(a + da, 1e-9), 1.0), **kw)
        assert near.load_power <= best.load_power * (1.0 + 1e-9)


@PROPS
@given(env=environments, fraction=st.floats(0.01, 0.99))
def test_at_power_property(env, fraction):
    kw = conditions(**env)
    best = bare_generator_max_power(**kw)
    if not best.valid:
        return
    pt = bare_generator_at_power(fraction * best.load_power, **kw)
    assert pt.valid
    assert pt.load_power == pytest.approx(fraction * best.load_power, rel=1e-6)
    assert pt.tip_potential < best.tip_potential
    assert pt.efficiency >= best.efficiency


@PROPS
@given(env=environments, bare_fraction=st.floats(0.01, 1.0), cap=st.one_of(st.none(), st.floats(0.05, 20.0)))
def test_thruster_invariants(env, bare_fraction, cap):
    kw = conditions(**env)
    b_perp = kw["scales"].motional_field / V_ORBIT
    pt = bare_thruster(bare_length=bare_fraction * kw["length"], magnetic_field_perp=b_perp, thrust_cap=cap, **kw)
    if not pt.valid:
        assert cap is not None and pt.current == 0.0
        return
    assert 0.0 < pt.efficiency <= 1.0
    assert pt.ohmic_heat >= 0.0
    assert pt.current_length_integral <= pt.current * pt.effective_length * (1.0 + 1e-12)
    assert pt.supply_voltage > pt.cathode_drop + pt.impedance_drop
    if cap is not None:
        assert b_perp * pt.current_length_integral <= cap


# --------------------------------------------------------------------------------------
# OML ion collection on the negative part B–C (FLAG B9) and the fixed load
# --------------------------------------------------------------------------------------

MU_OXYGEN = math.sqrt(M_E / (16.0 * 1.66053906660e-27))  # √(m_e/m_i), O+


def test_ion_law_is_the_oml_current_of_a_uniformly_biased_segment():
    """The normalised ion law di/dξ = −(3/4) μ ψ^(1/2) is, in SI, the OML current e n d ℓ √(2 e V/m_i)
    that a segment of length ℓ collects at a uniform bias −V (the electron law of eq 62 with m_i)."""
    n_e, length_seg, bias = 5e11, 250.0, 120.0
    sc = conditions(n_e, 4500.0)["scales"]
    m_i = 16.0 * 1.66053906660e-27
    oml = E_CHARGE * n_e * D_WIRE * length_seg * math.sqrt(2.0 * E_CHARGE * bias / m_i)
    model = 0.75 * MU_OXYGEN * math.sqrt(bias / sc.voltage) * (length_seg / sc.length) * sc.current
    assert model == pytest.approx(oml, rel=1e-12)
    assert 1.0 / MU_OXYGEN == pytest.approx(171.0, abs=0.5)  # the "×171 smaller" of §2.3.3


def _integrate_with_ions(phi_a: float, xi_c: float, mu: float):
    """Eqs 62–63 normalised over the whole tether, with di/dξ = −(3/4) μ (−ϕ)^(1/2) where ϕ < 0.

    Returns ϕ_C, i_C, ∫i dξ, ∫i² dξ and ∫ϕ di (the sheath losses of electrons and ions)."""

    def rhs(_x, y):
        phi, i = y[0], y[1]
        di = 0.75 * math.sqrt(phi) if phi > 0.0 else -0.75 * mu * math.sqrt(-phi)
        return [i - 1.0, di, i, i * i, phi * di]

    sol = solve_ivp(rhs, (0.0, xi_c), [phi_a, 0.0, 0.0, 0.0, 0.0], rtol=1e-12, atol=1e-14)
    assert sol.success
    return tuple(float(v) for v in sol.y[:, -1])


@pytest.mark.parametrize("n_e, v_ind, phi_a", [(5e11, 4500.0, 0.68), (1e11, 3000.0, 0.43)])
def test_generator_with_ion_collection_against_direct_integration(n_e, v_ind, phi_a):
    kw = conditions(n_e, v_ind)
    sc: BareScales = kw["scales"]
    pt = bare_generator(phi_a, ion_mass_ratio=MU_OXYGEN, **kw)
    assert pt.valid, pt.reason
    xi_c = kw["length"] / sc.length
    phi_c, i_c, s1, s2, s3 = _integrate_with_ions(phi_a, xi_c, MU_OXYGEN)
    assert pt.current == pytest.approx(i_c * sc.current, rel=1e-8)
    assert pt.load_voltage == pytest.approx(-phi_c * sc.voltage - pt.cathode_drop - pt.impedance_drop, rel=1e-8)
    assert pt.current_length_integral == pytest.approx(s1 * sc.current * sc.length, rel=1e-8)
    assert pt.ohmic_heat == pytest.approx(s2 * sc.current * sc.voltage, rel=1e-8)
    mech = sc.motional_field * pt.current_length_integral
    losses = pt.load_power + pt.current * (pt.cathode_drop + pt.impedance_drop) + pt.ohmic_heat
    assert mech == pytest.approx(losses + s3 * sc.current * sc.voltage, rel=1e-8)
    # the ions lower the current towards the cathode, by a fraction of order 1/171
    without = bare_generator(phi_a, **kw)
    assert pt.collecting_length == pytest.approx(without.collecting_length, rel=1e-12)  # A–B unchanged
    drop = 1.0 - pt.current / without.current
    assert 1e-4 < drop < 3.0 / 171.0


def test_ion_collection_off_is_the_thesis_model():
    kw = conditions(5e11, 4500.0)
    assert bare_generator_max_power(ion_mass_ratio=0.0, **kw) == bare_generator_max_power(**kw)
    with pytest.raises(ParameterError, match="ion_mass_ratio"):
        bare_generator(0.5, ion_mass_ratio=1.5, **kw)


@pytest.mark.parametrize("mu", [0.0, MU_OXYGEN])
@pytest.mark.parametrize("load", [20.0, 180.0, 2000.0])
def test_fixed_load_closes_the_circuit_through_the_resistor(load, mu):
    """V_load = I_L R_L at the returned point, and it lies on the generator curve (eq 71)."""
    from components.models.bare import generator_problem

    kw = conditions(5e11, 4500.0)
    gen = generator_problem(ion_mass_ratio=mu, **kw)
    pt = gen.at_load_resistance(load)
    assert pt.valid, pt.reason
    assert pt.load_voltage == pytest.approx(pt.current * load, rel=1e-9)
    again = gen.point_at(pt.tip_potential / kw["scales"].voltage)
    assert again.current == pytest.approx(pt.current, rel=1e-12)
    # a larger load takes less current (R_L(ϕ_A) falls monotonically along the curve)
    assert gen.at_load_resistance(2.0 * load).current < pt.current
    with pytest.raises(ParameterError, match="load_resistance"):
        gen.at_load_resistance(0.0)
