"""Anode plasma contactor: Gerver model (eq. 24) and the neutral-gas extension (eq. 59a).

Reference values: model-notes §2.2 (β16 = 1.8105e10, B = 3e-5 T, J = 5e-3 A/m², I_i = 1 A,
μ = 40) and §3 (limit f → 1, ᾱ at f = 0.5, eq. 25 for argon).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from components.constants import E_CHARGE, EPS0, M_E, M_P
from components.models.contactor import (
    BETA16,
    ContactorAnode,
    anode_mass_flow,
    anode_mass_flow_per_ampere_year,
    beta52,
    exit_mean_free_path,
    gerver_cloud_radius,
    gerver_denominator,
    gerver_drop,
    neutral_gas_terms,
)

B, J, II, MU = 3e-5, 5e-3, 1.0, 40.0


def test_beta16_corrected_value():
    # FLAG G2: m_e^(-1/2); the printed m_e^(+1/2) gives ~1.6e-20
    assert BETA16 == pytest.approx(1.8105e10, rel=1e-4)
    printed = (2**1.75 / 0.01) * (4 * math.pi) ** 1.5 * EPS0**0.5 * E_CHARGE**1.25 * M_P**-0.75 * M_E**0.5
    assert printed < 1e-19


def test_denominator_reference():
    # model-notes: D = 3.505 A (the φ0 references below correspond to D = 3.5117 A; 0.2 % apart)
    assert gerver_denominator(B, J, II, MU) == pytest.approx(3.505, rel=3e-3)


@pytest.mark.parametrize("current, phi0, rel", [(5.0, 2.83, 2e-3), (8.0, 249.0, 2e-3), (10.0, 1861.0, 1e-3)])
def test_gerver_drop_reference(current, phi0, rel):
    assert gerver_drop(current, II, B, J, MU) == pytest.approx(phi0, rel=rel)


def test_cloud_radius_reference():
    assert gerver_cloud_radius(8.0, II, J) == pytest.approx(14.9, abs=0.05)
    assert ContactorAnode(II, B, J, MU, 1.0).cloud_radius(8.0) == pytest.approx(14.927, rel=1e-4)


def test_eq24_scaling():
    """φ0 ∝ (I − I_i)^8 B^8 μ^-3 I_i^-6 J^-4 (model-notes §2.2)."""
    base = gerver_drop(6.0, 1.0, B, J, MU)
    assert gerver_drop(11.0, 1.0, B, J, MU) / base == pytest.approx(2.0**8, rel=1e-12)
    assert gerver_drop(6.0, 1.0, 2 * B, J, MU) / base == pytest.approx(2.0**8, rel=1e-12)
    assert gerver_drop(6.0, 1.0, B, 2 * J, MU) / base == pytest.approx(2.0**-4, rel=1e-12)
    assert gerver_drop(6.0, 1.0, B, J, 2 * MU) / base == pytest.approx(2.0**-3, rel=1e-12)


def test_drop_is_zero_at_and_below_ion_current():
    assert gerver_drop(1.0, 1.0, B, J) == 0.0
    assert gerver_drop(0.5, 1.0, B, J) == 0.0
    assert neutral_gas_terms(0.5, 1.0, 0.5, B, J).drop == 0.0


@pytest.mark.parametrize("electron_current", [0.5, 2.0, 4.0, 7.0, 9.0, 13.0])
@pytest.mark.parametrize("ion_current", [0.1, 1.0, 2.0])
def test_eq59a_reduces_to_eq24_as_f_to_1(electron_current, ion_current):
    """Mandatory limit test (model-notes §3): eq. 59a with β52 → eq. 24 with the corrected β16."""
    current = ion_current + electron_current
    ref = gerver_drop(current, ion_current, B, J, MU)
    for f in (1.0 - 1e-9, 1.0 - 1e-7, 1.0):
        assert neutral_gas_terms(current, ion_current, f, B, J, MU).drop == pytest.approx(ref, rel=1e-5)
    # at exactly f = 1 (λ = ∞, k = 0) the identity (J ψ²/(32 e β52))^4 = ((I − I_i)/D)^8 is exact
    psi = (current - ion_current) / (2 * math.pi * J)
    exact = (J * psi**2 / (32 * E_CHARGE * beta52(ion_current, B, MU))) ** 4
    assert exact == pytest.approx(ref, rel=1e-12)


def test_neutral_gas_terms_at_f_half():
    """ᾱ = 0.030 at I_ia0 = 1 A, f = 0.5, v = 10 m/s, a0 = 5 cm, σ = 7.55e-21 (model-notes §3)."""
    t = neutral_gas_terms(9.66, 1.0, 0.5, B, J, MU)
    assert t.alpha_bar == pytest.approx(0.030, abs=5e-4)
    assert t.lambda_n0 == pytest.approx(E_CHARGE * 10 * math.pi * 0.05**2 / 7.55e-21, rel=1e-12)
    assert t.alpha == pytest.approx(0.05 * t.alpha_bar, rel=1e-12)
    assert t.phi == pytest.approx(8.66, rel=1e-12)
    assert t.k1 == pytest.approx(2 * t.beta52 * (1 + 1.5 * t.alpha_bar * t.phi), rel=1e-12)
    assert t.k2 == pytest.approx(0.75 * math.pi * t.beta52 * t.alpha * t.phi, rel=1e-12)
    assert t.psi == pytest.approx(math.exp(-t.alpha_bar) * 8.66 / (2 * math.pi * J), rel=1e-12)
    assert not t.guard_active
    # the thesis's own a0/λ = 2.7 at f = 0.1, v = 1 m/s (FLAG N1: this is how σ_en = 7.55e-21 follows)
    lam = exit_mean_free_path(1.0, 0.1, gas_velocity=1.0)
    assert 0.05 / lam == pytest.approx(2.7, rel=2e-3)


def test_log_term_is_small():
    """FLAG N5: the dimensional-log term changes φ0 by < 0.1 %."""
    t = neutral_gas_terms(9.66, 1.0, 0.5, B, J, MU)
    k = t.k
    log_term = (k * k * t.psi - k**4) * math.log(t.k1 * math.sqrt(t.psi) - t.k2)
    assert abs(log_term) / (0.25 * t.psi**2) < 1e-3


def test_ionized_fraction_at_f_half():
    """About a quarter of the neutrals are ionized at the f = 0.5 optimum (I = 9.66 A): 0.26."""
    a = ContactorAnode(1.0, B, J, MU, 0.5)
    assert a.ionized_neutral_fraction(9.66) == pytest.approx(0.26, abs=0.005)


def test_mass_flow_argon():
    assert anode_mass_flow_per_ampere_year(40.0, 1.0) == pytest.approx(13.1, rel=0.01)
    assert anode_mass_flow(2.0, 40.0, 0.5) == pytest.approx(4 * anode_mass_flow(1.0, 40.0, 1.0), rel=1e-12)
    assert ContactorAnode(1.0, B, J, MU, 0.5).mass_flow == pytest.approx(anode_mass_flow(1.0, 40.0, 0.5))


def test_anode_uses_eq24_only_near_full_ionization():
    assert ContactorAnode(1.0, B, J, MU, 1.0).uses_eq24
    assert ContactorAnode(1.0, B, J, MU, 1 - 1e-10).uses_eq24
    assert not ContactorAnode(1.0, B, J, MU, 0.99999).uses_eq24


def test_anode_matches_module_functions():
    a24 = ContactorAnode(1.0, B, J, MU, 1.0)
    a59 = ContactorAnode(1.0, B, J, MU, 0.5)
    for i in (1.2, 4.0, 9.0):
        assert a24.drop(i) == pytest.approx(gerver_drop(i, 1.0, B, J, MU), rel=1e-13)
        assert a59.drop(i) == pytest.approx(neutral_gas_terms(i, 1.0, 0.5, B, J, MU).drop, rel=1e-13)


@pytest.mark.parametrize("f", [1.0, 0.99999, 0.5, 0.1])
@pytest.mark.parametrize("phi", [1e-6, 0.5, 30.0, 300.0, 3000.0])
def test_inverse_round_trip(f, phi):
    a = ContactorAnode(1.0, B, J, MU, f)
    i = a.current_at_drop(phi)
    assert i > 1.0
    assert a.drop(i) == pytest.approx(phi, rel=1e-9)


def test_inverse_closed_form_eq24():
    a = ContactorAnode(1.0, B, J, MU, 1.0)
    assert a.current_at_drop(249.277) == pytest.approx(8.0, rel=1e-6)
    assert a.current_at_drop(0.0) == 1.0


def test_guard_small_currents_continuous_and_nonnegative():
    """FLAG N5 guard: near I_ia0 (r1 ≲ k) φ0 is clamped ≥ 0 and continuous."""
    a = ContactorAnode(1.0, B, J, MU, 0.1)
    k_terms = neutral_gas_terms(1.0 + 1e-9, 1.0, 0.1, B, J, MU)
    assert k_terms.drop >= 0.0
    prev = 0.0
    for e in range(-12, 0):
        v = a.drop(1.0 + 10.0**e)
        assert v >= prev
        prev = v


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="ion_current"):
        ContactorAnode(0.0, B, J)
    with pytest.raises(ValueError, match=r"\|B\|"):
        ContactorAnode(1.0, 0.0, J)
    with pytest.raises(ValueError, match="j_e_sat"):
        ContactorAnode(1.0, B, -1.0)
    with pytest.raises(ValueError, match="ionization_fraction"):
        ContactorAnode(1.0, B, J, ionization_fraction=1.5)


@settings(max_examples=60, deadline=None)
@given(
    i1=st.floats(1e-4, 30.0),
    di=st.floats(1e-6, 20.0),
    ion=st.floats(0.1, 3.0),
    f=st.sampled_from([1.0, 0.99999, 0.7, 0.5, 0.25, 0.1]),
    b=st.floats(1e-5, 6e-5),
    j=st.floats(1e-4, 2e-2),
)
def test_anode_drop_monotone_in_current(i1, di, ion, f, b, j):
    a = ContactorAnode(ion, b, j, MU, f)
    lo = ion + i1
    assert a.drop(lo + di) >= a.drop(lo)
    assert a.cloud_radius(lo + di) > a.cloud_radius(lo)


@settings(max_examples=200, deadline=None)
@given(
    excess=st.one_of(st.floats(-1.0, 1e-6), st.floats(1e-12, 1e-3), st.floats(1e-3, 50.0)),
    ion=st.floats(0.05, 5.0),
    f=st.sampled_from([1.0, 1.0 - 1e-10, 0.99999, 0.9, 0.5, 0.1, 0.01]),
    b=st.floats(1e-5, 6e-5),
    j=st.floats(1e-4, 2e-2),
)
def test_drop_function_is_drop_bit_for_bit(excess, ion, f, b, j):
    """The solvers' closure gives exactly :meth:`ContactorAnode.drop` (eq. 24 and eq. 59a, the
    FLAG N5 guards included): the same floating-point operations in the same order."""
    a = ContactorAnode(ion, b, j, MU, f)
    fast = a.drop_function()
    for i in (ion + excess, ion * (1.0 + excess), ion):
        assert fast(i) == a.drop(i)
        assert math.copysign(1.0, fast(i)) == math.copysign(1.0, a.drop(i))


def test_drop_function_covers_the_guarded_branches():
    """Each branch of eq. 59a agrees too: the log term, and the FLAG N5 guard (r1 ≤ k: the log
    dropped, the bracket ≤ 0, φ0 = 0), at a strongly neutral-gas contactor (ᾱ ≈ 3)."""
    a = ContactorAnode(1.0, B, 100.0, MU, 0.01)
    fast = a.drop_function()
    assert not a.guard_active(1.0001) and a.drop(1.0001) > 0.0
    assert a.guard_active(2.0) and a.drop(2.0) == 0.0
    assert not a.guard_active(30.0) and a.drop(30.0) > 0.0
    for i in (1.0, 1.0001, 2.0, 30.0):
        assert fast(i) == a.drop(i)


@pytest.mark.parametrize("f", [1.0, 0.99999, 0.1, 0.01])
def test_drop_and_guard_is_drop_and_guard_active(f):
    a = ContactorAnode(1.0, B, 100.0 if f == 0.01 else J, MU, f)
    for i in (0.5, 1.0, 1.0001, 2.0, 30.0):
        assert a.drop_and_guard(i) == (a.drop(i), a.guard_active(i))
