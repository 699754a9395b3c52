"""Anodic plasma contactor: Gerver et al. model and its neutral-gas extension (model-notes §2–3).

Gerver, Hastings and Oberhardt model (thesis §2.3.1, eqs 5–25), fully ionized emission::

    φ0 = [ (I − I_i) / D ]^8,   D = (16π / (B √β16)) (J_e∞)^(1/2) I_i^(3/4) μ^(3/8)          (eq. 24)
    β16 = (2^(7/4)/0.01) (4π)^(3/2) ε0^(1/2) e^(5/4) m_p^(−3/4) m_e^(−1/2) = 1.8105e10 SI    (eq. 16b)
    r1  = sqrt((I − I_i) / (2π J_e∞))                                                         (eq. 23)

FLAG G1: the exponent of I_i in eqs 16a–21 is −3/2 (printed +3/2); eqs 22 and 24 are
consistent with the corrected sign.  FLAG G2: β16 has m_e^(−1/2) (printed +1/2, which gives
φ0 ~ 1e-120 V).  FLAG G3: "Γ_1²" in eq. 21 is r1²; the T_e-gradient term is dropped.
FLAG G4: three different quantities are called β in the thesis; here they are ``BETA16``
(eq. 16b), ``D`` (the denominator of eq. 24, the "β" of eq. 140) and ``beta52`` (eq. 52b).
FLAG G5: the double-layer condition eq. 9 is not imposed (z0 → ∞).  FLAG G6: J_e∞ is the
ambient saturation current density e n_e sqrt(kT_e/(2π m_e)) of eq. 10e (an input here).

Neutral-gas emission / external ionization (thesis §2.3.2, eqs 26–61), ionization fraction f::

    λ_n0 = e v A / [ I_ia0 (1/f − 1) σ_en ],  A = π a0²                          (eq. 61, FLAG N7: a0 = 5 cm)
    ᾱ = a0/λ_n0,  α = a0²/λ_n0,  Φ = (I − I_ia0)/I_ia0
    β52 = ( I_ia0 / (4π e sqrt(2e/m_i)) )^(3/2) · 0.01 sqrt(m_e/ε0) / B²            (eq. 52b)
    k1 = 2 β52 (1 + 3ᾱΦ/2),  k2 = (3/4) π β52 α Φ,  k = k2/k1                      (eqs 52d,e)
    ψ  = e^(−ᾱ) (I − I_ia0) / (2π J_e∞)  (= r1²)                                     (eqs 46a, 59b)
    φ0 = (J_e∞/(4 e k1))^4 [ ψ²/4 + (2/3) k ψ^(3/2) − k²ψ/2 − k³ψ^(1/2)
                             + (k²ψ − k⁴) ln(k1 ψ^(1/2) − k2) ]^4                   (eq. 59a)

FLAGs N2–N4 are typos of the derivation (a0², the garbled eq. 43, 2J_e∞ r/e) that do not
change eq. 59a.  FLAG N5: the log has a dimensional argument (indefinite antiderivative);
it is implemented as printed (< 0.1 % effect) with the guard k1 ψ^(1/2) − k2 > 0: for
r1 ≤ k the log term is dropped (its coefficient k²(ψ − k²) vanishes there, so φ0 stays
continuous), and a bracket ≤ 0 (r1 within about 1 % of k, I − I_ia0 ≲ 1e-5 A) gives φ0 = 0.
FLAG N1: σ_en = 7.55e-21 m² (from the thesis's a0/λ_n0 = 2.7 at f = 0.1, v = 1 m/s; fits
every Fig. 21 claim).  FLAG N6: the "n_n0,max ≈ 1e19 m⁻³" of eq. 46b is not used.  The
expansion needs ᾱ ≪ 1: the thesis rejects ᾱ = 2.7; callers flag ᾱ above a threshold
(0.3 by default in the tether component).  FLAG N8: later runs use f = 0.99999.

As f → 1, λ_n0 → ∞, k → 0 and eq. 59a reduces exactly to eq. 24 with the corrected β16
(φ0 = (J ψ²/(32 e β52))^4); :class:`ContactorAnode` uses eq. 24 when f ≥ 1 − 1e-9.

Mass flow (eq. 25): ṁ/I = m_i/(e δ f) with δ = I/I_ia0, i.e. ṁ = m_i I_ia0/(e f)
(13.1 kg per ion-ampere-year for argon at f = 1).

The contactor is only defined for I ≥ I_ia0 (electron current I_e = I − I_ia0 ≥ 0, §5.7.1):
the drop is 0 at and below I_ia0.  Plain ``math`` floats throughout (the operating-point
solvers evaluate the drop tens of times per macro step).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from components.constants import E_CHARGE, EPS0, M_E, M_P, SECONDS_PER_YEAR
from components.models.lazy_scipy import brentq

#: β of eq. 16b with the corrected m_e^(−1/2) (FLAG G2), SI.
BETA16 = (2.0**1.75 / 0.01) * (4.0 * math.pi) ** 1.5 * math.sqrt(EPS0) * E_CHARGE**1.25 * M_P**-0.75 / math.sqrt(M_E)
#: Default electron–neutral ionization cross-section σ_en, m² (FLAG N1).
SIGMA_EN = 7.55e-21
#: Default exit radius a0 (anode radius and exit-area radius, FLAG N7), m.
EXIT_RADIUS = 0.05
#: Default neutral-gas exit velocity v, m/s (§5.1).
GAS_VELOCITY = 10.0
#: Default ion molecular weight μ (argon).
MOLECULAR_WEIGHT = 40.0
#: Ionization fractions f ≥ 1 − this use eq. 24 instead of eq. 59a.
FULL_IONIZATION_TOLERANCE = 1e-9
#: Anomalous-collision coefficient ν_e = 0.01 ω_pe (eq. 7).
NU_COEFF = 0.01


def ion_mass(molecular_weight: float = MOLECULAR_WEIGHT) -> float:
    """Ion mass m_i = μ m_p, kg (eq. 16b convention)."""
    return molecular_weight * M_P


def gerver_denominator(
    b: float, j_e_sat: float, ion_current: float, molecular_weight: float = MOLECULAR_WEIGHT
) -> float:
    """D = (16π/(B √β16)) J_e∞^(1/2) I_i^(3/4) μ^(3/8), A (eq. 24; the "β" of eq. 140, FLAG G4).

    Parameters: |B| in T, J_e∞ in A/m², I_i (emitted ion current) in A, μ dimensionless.
    """
    return 16.0 * math.pi / (b * math.sqrt(BETA16)) * math.sqrt(j_e_sat) * ion_current**0.75 * molecular_weight**0.375


def gerver_drop(
    current: float, ion_current: float, b: float, j_e_sat: float, molecular_weight: float = MOLECULAR_WEIGHT
) -> float:
    """Anode drop φ0 = ((I − I_i)/D)^8, V (eq. 24 with β16 corrected, FLAGs G1–G3); 0 for I ≤ I_i."""
    if current <= ion_current:
        return 0.0
    u = (current - ion_current) / gerver_denominator(b, j_e_sat, ion_current, molecular_weight)
    u2 = u * u
    u4 = u2 * u2
    return u4 * u4


def gerver_cloud_radius(current: float, ion_current: float, j_e_sat: float) -> float:
    """Cloud radius r1 = sqrt((I − I_i)/(2π J_e∞)), m (eq. 23); 0 for I ≤ I_i."""
    if current <= ion_current:
        return 0.0
    return math.sqrt((current - ion_current) / (2.0 * math.pi * j_e_sat))


def beta52(ion_current: float, b: float, molecular_weight: float = MOLECULAR_WEIGHT) -> float:
    """β52 = (I_ia0/(4π e sqrt(2e/m_i)))^(3/2) · 0.01 sqrt(m_e/ε0)/B², SI (eq. 52b, FLAG G4)."""
    base = ion_current / (4.0 * math.pi * E_CHARGE * math.sqrt(2.0 * E_CHARGE / ion_mass(molecular_weight)))
    return base**1.5 * NU_COEFF * math.sqrt(M_E / EPS0) / (b * b)


def exit_mean_free_path(
    ion_current: float,
    ionization_fraction: float,
    gas_velocity: float = GAS_VELOCITY,
    exit_radius: float = EXIT_RADIUS,
    sigma_en: float = SIGMA_EN,
) -> float:
    """Electron–neutral ionization mean free path at the exit λ_n0, m (eq. 61; ``inf`` for f = 1).

    λ_n0 = e v A / [I_ia0 (1/f − 1) σ_en] with A = π a0² (FLAG N7) and σ_en of FLAG N1.
    """
    neutral = ion_current * (1.0 / ionization_fraction - 1.0)  # eq. 60, I_na0
    if neutral <= 0.0:
        return math.inf
    return E_CHARGE * gas_velocity * math.pi * exit_radius * exit_radius / (neutral * sigma_en)


@dataclass(frozen=True)
class NeutralGasTerms:
    """The intermediate quantities of eq. 59a at one current (for inspection and tests)."""

    lambda_n0: float  #: exit mean free path λ_n0, m (eq. 61)
    alpha_bar: float  #: ᾱ = a0/λ_n0
    alpha: float  #: α = a0²/λ_n0, m
    phi: float  #: Φ = (I − I_ia0)/I_ia0
    beta52: float  #: β52 (eq. 52b), SI
    k1: float  #: eq. 52d
    k2: float  #: eq. 52e
    k: float  #: k2/k1, m
    psi: float  #: ψ = r1², m² (eq. 59b)
    bracket: float  #: the bracket of eq. 59a, m⁴
    guard_active: bool  #: k1 ψ^(1/2) − k2 ≤ 0 or bracket ≤ 0 (FLAG N5 guard)
    drop: float  #: φ0, V (eq. 59a)


def _eq59a(current, ion_current, alpha_bar, alpha, exp_neg_alpha_bar, b52, j_e_sat):
    """Eq. 59a core; returns (φ0, k1, k2, k, ψ, bracket, guard_active)."""
    phi = (current - ion_current) / ion_current
    k1 = 2.0 * b52 * (1.0 + 1.5 * alpha_bar * phi)
    k2 = 0.75 * math.pi * b52 * alpha * phi
    k = k2 / k1
    psi = exp_neg_alpha_bar * (current - ion_current) / (2.0 * math.pi * j_e_sat)
    r = math.sqrt(psi)
    k_sq = k * k
    bracket = 0.25 * psi * psi + (2.0 / 3.0) * k * psi * r - 0.5 * k_sq * psi - k_sq * k * r
    guard = False
    if k > 0.0:
        arg = k1 * r - k2
        if arg > 0.0 and r > k:
            bracket += (k_sq * psi - k_sq * k_sq) * math.log(arg)
        else:
            guard = True  # FLAG N5: r1 ≤ k, the log term's coefficient k²(ψ − k²) ≤ 0 → dropped
    if bracket <= 0.0:
        return 0.0, k1, k2, k, psi, bracket, True
    u = j_e_sat * bracket / (4.0 * E_CHARGE * k1)
    u2 = u * u
    return u2 * u2, k1, k2, k, psi, bracket, guard


def neutral_gas_terms(
    current: float,
    ion_current: float,
    ionization_fraction: float,
    b: float,
    j_e_sat: float,
    molecular_weight: float = MOLECULAR_WEIGHT,
    gas_velocity: float = GAS_VELOCITY,
    exit_radius: float = EXIT_RADIUS,
    sigma_en: float = SIGMA_EN,
) -> NeutralGasTerms:
    """All the quantities of the neutral-gas anode I–V relation at current I (eqs 52, 59–61).

    ``.drop`` is the anode drop φ0 of eq. 59a (FLAGs N1–N8), V; 0 for I ≤ I_ia0.
    """
    lam = exit_mean_free_path(ion_current, ionization_fraction, gas_velocity, exit_radius, sigma_en)
    alpha_bar = exit_radius / lam
    alpha = exit_radius * alpha_bar
    b52 = beta52(ion_current, b, molecular_weight)
    if current <= ion_current:
        return NeutralGasTerms(lam, alpha_bar, alpha, 0.0, b52, 2.0 * b52, 0.0, 0.0, 0.0, 0.0, False, 0.0)
    drop, k1, k2, k, psi, bracket, guard = _eq59a(
        current, ion_current, alpha_bar, alpha, math.exp(-alpha_bar), b52, j_e_sat
    )
    phi = (current - ion_current) / ion_current
    return NeutralGasTerms(lam, alpha_bar, alpha, phi, b52, k1, k2, k, psi, bracket, guard, drop)


def anode_mass_flow(
    ion_current: float, molecular_weight: float = MOLECULAR_WEIGHT, ionization_fraction: float = 1.0
) -> float:
    """Anode gas mass flow ṁ = m_i I_ia0/(e f), kg/s (eq. 25)."""
    return ion_mass(molecular_weight) * ion_current / (E_CHARGE * ionization_fraction)


def anode_mass_flow_per_ampere_year(
    molecular_weight: float = MOLECULAR_WEIGHT, ionization_fraction: float = 1.0
) -> float:
    """ṁ per ion ampere, kg/(A·yr) (eq. 25; argon, f = 1: 13.2, the thesis's "about 13.1")."""
    return anode_mass_flow(1.0, molecular_weight, ionization_fraction) * SECONDS_PER_YEAR


class ContactorAnode:
    """The anode I–V characteristic for fixed conditions: eq. 24 (f ≥ 1 − 1e-9) or eq. 59a.

    Parameters
    ----------
    ion_current:
        Emitted ion current I_ia0, A (> 0).
    b:
        |B| at the contactor, T (> 0).
    j_e_sat:
        Ambient electron saturation current density J_e∞, A/m² (eq. 10e, > 0).
    molecular_weight:
        μ of the emitted gas (argon 40).
    ionization_fraction:
        f ∈ (0, 1]; eq. 24 when f ≥ 1 − ``full_ionization_tolerance``, else eq. 59a.
    gas_velocity, exit_radius, sigma_en:
        v (m/s), a0 (m, FLAG N7) and σ_en (m², FLAG N1) of eq. 61.

    All the current-independent factors are computed once here; :meth:`drop` is then a few
    float operations per call.
    """

    __slots__ = (
        "ion_current",
        "b",
        "j_e_sat",
        "molecular_weight",
        "ionization_fraction",
        "gas_velocity",
        "exit_radius",
        "sigma_en",
        "uses_eq24",
        "denominator",
        "beta52",
        "lambda_n0",
        "alpha_bar",
        "alpha",
        "exp_neg_alpha_bar",
        "full_ionization_tolerance",
        "_drop_function",
        "_drop_factors",
    )

    def __init__(
        self,
        ion_current: float,
        b: float,
        j_e_sat: float,
        molecular_weight: float = MOLECULAR_WEIGHT,
        ionization_fraction: float = 1.0,
        gas_velocity: float = GAS_VELOCITY,
        exit_radius: float = EXIT_RADIUS,
        sigma_en: float = SIGMA_EN,
        full_ionization_tolerance: float = FULL_IONIZATION_TOLERANCE,
    ) -> None:
        problems = []
        if not ion_current > 0.0:
            problems.append(f"ion_current = {ion_current!r} A must be > 0")
        if not b > 0.0:
            problems.append(f"|B| = {b!r} T must be > 0")
        if not j_e_sat > 0.0:
            problems.append(f"j_e_sat = {j_e_sat!r} A/m2 must be > 0")
        if not 0.0 < ionization_fraction <= 1.0:
            problems.append(f"ionization_fraction = {ionization_fraction!r} must be in (0, 1]")
        if problems:
            raise ValueError("contactor anode: " + "; ".join(problems))
        self.ion_current = float(ion_current)
        self.b = float(b)
        self.j_e_sat = float(j_e_sat)
        self.molecular_weight = float(molecular_weight)
        self.ionization_fraction = float(ionization_fraction)
        self.gas_velocity = float(gas_velocity)
        self.exit_radius = float(exit_radius)
        self.sigma_en = float(sigma_en)
        self.full_ionization_tolerance = float(full_ionization_tolerance)
        self.uses_eq24 = ionization_fraction >= 1.0 - full_ionization_tolerance
        self.denominator = gerver_denominator(b, j_e_sat, ion_current, molecular_weight)
        self.beta52 = beta52(ion_current, b, molecular_weight)
        if self.uses_eq24:
            self.lambda_n0 = math.inf
            self.alpha_bar = 0.0
        else:
            self.lambda_n0 = exit_mean_free_path(ion_current, ionization_fraction, gas_velocity, exit_radius, sigma_en)
            self.alpha_bar = exit_radius / self.lambda_n0
        self.alpha = exit_radius * self.alpha_bar
        self.exp_neg_alpha_bar = math.exp(-self.alpha_bar)
        self._drop_function: Callable[[float], float] | None = None
        self._drop_factors: tuple | None = None

    def with_ion_current(self, ion_current: float) -> ContactorAnode:
        """The same contactor (gas, f, exit, B, J_e∞) emitting ``ion_current`` instead (the I_ia0 ramp, FLAG K1)."""
        return ContactorAnode(
            ion_current,
            self.b,
            self.j_e_sat,
            molecular_weight=self.molecular_weight,
            ionization_fraction=self.ionization_fraction,
            gas_velocity=self.gas_velocity,
            exit_radius=self.exit_radius,
            sigma_en=self.sigma_en,
            full_ionization_tolerance=self.full_ionization_tolerance,
        )

    # --- I–V characteristic -------------------------------------------------------------

    def drop(self, current: float) -> float:
        """Anode drop ΔV_A = φ0(I), V (eq. 24 or 59a); 0 for I ≤ I_ia0."""
        if current <= self.ion_current:
            return 0.0
        if self.uses_eq24:
            u = (current - self.ion_current) / self.denominator
            u2 = u * u
            u4 = u2 * u2
            return u4 * u4
        return _eq59a(
            current, self.ion_current, self.alpha_bar, self.alpha, self.exp_neg_alpha_bar, self.beta52, self.j_e_sat
        )[0]

    __call__ = drop

    def drop_function(self) -> Callable[[float], float]:
        """:meth:`drop` as a closure with every current-independent factor hoisted: the same
        floating-point operations in the same order (bit-identical results, checked in the tests),
        without the attribute look-ups and the tuple of :func:`_eq59a` (the operating-point
        solvers' inner loop).  Made once per anode."""
        if self._drop_function is None:
            self._drop_function = self._make_drop_function()
        return self._drop_function

    def drop_factors(self) -> tuple[float, bool, float, float, float, float, float, float, float, float]:
        """The current-independent factors of :meth:`drop` and :meth:`cloud_radius`: (I_ia0, uses
        eq. 24, D, 2β52, 1.5ᾱ, 0.75π β52 α, e^(−ᾱ), 2π J_e∞, J_e∞, 4e), each grouped as Python
        evaluates the products of :func:`_eq59a` (left to right).  :meth:`drop_function` and the
        compiled kernel (components/kernels/tether.pyx) use them.  Made once per anode."""
        if self._drop_factors is None:
            self._drop_factors = (
                self.ion_current,
                self.uses_eq24,
                self.denominator,
                2.0 * self.beta52,
                1.5 * self.alpha_bar,
                0.75 * math.pi * self.beta52 * self.alpha,
                self.exp_neg_alpha_bar,
                2.0 * math.pi * self.j_e_sat,
                self.j_e_sat,
                4.0 * E_CHARGE,
            )
        return self._drop_factors

    def _make_drop_function(self) -> Callable[[float], float]:
        i0, eq24, den, k1_factor, phi_factor, k2_factor, e_alpha, psi_den, j, u_den = self.drop_factors()
        if eq24:

            def drop24(current: float) -> float:
                if current <= i0:
                    return 0.0
                u = (current - i0) / den
                u2 = u * u
                u4 = u2 * u2
                return u4 * u4

            return drop24
        sqrt = math.sqrt
        log = math.log

        def drop59a(current: float) -> float:
            if current <= i0:
                return 0.0
            phi = (current - i0) / i0
            k1 = k1_factor * (1.0 + phi_factor * phi)
            k2 = k2_factor * phi
            k = k2 / k1
            psi = e_alpha * (current - i0) / psi_den
            r = sqrt(psi)
            k_sq = k * k
            bracket = 0.25 * psi * psi + (2.0 / 3.0) * k * psi * r - 0.5 * k_sq * psi - k_sq * k * r
            if k > 0.0:
                arg = k1 * r - k2
                if arg > 0.0 and r > k:
                    bracket += (k_sq * psi - k_sq * k_sq) * log(arg)
            if bracket <= 0.0:
                return 0.0
            u = j * bracket / (u_den * k1)
            u2 = u * u
            return u2 * u2

        return drop59a

    def guard_active(self, current: float) -> bool:
        """True if the FLAG N5 guard of eq. 59a is active at I (never for eq. 24)."""
        if self.uses_eq24 or current <= self.ion_current:
            return False
        return _eq59a(
            current, self.ion_current, self.alpha_bar, self.alpha, self.exp_neg_alpha_bar, self.beta52, self.j_e_sat
        )[6]

    def drop_and_guard(self, current: float) -> tuple[float, bool]:
        """(:meth:`drop`, :meth:`guard_active`) at I from one evaluation of eq. 59a."""
        if current <= self.ion_current:
            return 0.0, False
        if self.uses_eq24:
            return self.drop(current), False
        terms = _eq59a(
            current, self.ion_current, self.alpha_bar, self.alpha, self.exp_neg_alpha_bar, self.beta52, self.j_e_sat
        )
        return terms[0], terms[6]

    def cloud_radius(self, current: float) -> float:
        """Cloud radius r1 = sqrt(ψ), m (eq. 23, or 46a/59b with the e^(−ᾱ) factor)."""
        if current <= self.ion_current:
            return 0.0
        return math.sqrt(self.exp_neg_alpha_bar * (current - self.ion_current) / (2.0 * math.pi * self.j_e_sat))

    def current_at_drop(self, drop: float) -> float:
        """Inverse of the I–V relation: the contactor current I_A with φ0(I_A) = ``drop``, A.

        Eq. 24 inverts in closed form, I_A = I_ia0 + D φ^(1/8) (model-notes §5.3); eq. 59a by a
        secant iteration on φ0(I)^(1/8), which is nearly linear in I (Brent's method as a fallback).
        ``drop`` ≤ 0 gives I_ia0.
        """
        if drop <= 0.0:
            return self.ion_current
        root8 = drop**0.125
        guess = self.ion_current + self.denominator * root8
        if self.uses_eq24:
            return guess

        drop_of = self.drop_function()

        def g(i: float) -> float:
            return drop_of(i) ** 0.125 - root8

        # secant iteration from the eq. 24 value (φ0^(1/8) is nearly linear in I), bracketed fallback
        i1, g1 = guess, g(guess)
        if g1 == 0.0:
            return i1
        i2 = max(i1 - g1 * self.denominator, 0.5 * (self.ion_current + i1))
        g2 = g(i2)
        for _ in range(12):
            if g2 == 0.0:
                return i2
            if g2 == g1:
                break
            i3 = i2 - g2 * (i2 - i1) / (g2 - g1)
            if not i3 > self.ion_current:
                break
            i1, g1, i2 = i2, g2, i3
            g2 = g(i2)
            if abs(i2 - i1) <= 1e-13 * i2:
                return i2
        hi = guess
        for _ in range(200):
            if g(hi) >= 0.0:
                break
            hi = self.ion_current + 2.0 * (hi - self.ion_current)
        else:  # pragma: no cover - φ0 grows as (I − I_ia0)^8, so 200 doublings always suffice
            raise ValueError(f"contactor inverse: no current reaches φ0 = {drop} V")
        return brentq(g, self.ion_current, hi, xtol=1e-13, rtol=4.5e-15)

    # --- derived quantities ---------------------------------------------------------------

    @property
    def mass_flow(self) -> float:
        """Anode gas mass flow ṁ = m_i I_ia0/(e f), kg/s (eq. 25)."""
        return anode_mass_flow(self.ion_current, self.molecular_weight, self.ionization_fraction)

    def ionized_neutral_fraction(self, current: float) -> float:
        """Fraction of the emitted neutrals ionized by the inflowing electrons (eqs 44, 60).

        (I_i0 − I_ia0)/I_na0 = I_ea0 (1 − e^(−ᾱ)) / (I_ia0 (1/f − 1)); 0 for full ionization.
        """
        neutral = self.ion_current * (1.0 / self.ionization_fraction - 1.0)
        if neutral <= 0.0 or current <= self.ion_current:
            return 0.0
        return (current - self.ion_current) * (1.0 - self.exp_neg_alpha_bar) / neutral
