"""Operating-point solvers of the tether circuit (model-notes §1, §14; thesis §2.2, §4.3, eqs 2, 4, 124, 140–141).

Circuit (eqs 4a–4d), all drops ≥ 0 and the current I ≥ 0 its magnitude::

    generator   V_ind = ΔV_A(I) + ΔV_C(I) + I Z_I + I R_T + I R_L                  (4a)
                η = P_load/(V_ind I) = V_load/V_ind,  V_load = I R_L                    (4b, 4c)
    thruster    V_PS  = V_ind + ΔV_A(I) + ΔV_C(I) + I (Z_I + R_T)                        (4d)
                η = mechanical/supply power = V_ind/V_PS (model-notes §1)

Sign conventions.  ``V_ind`` here is the magnitude |(v × B)·L| (eq. 2b).  The current is
the magnitude of the circuit current; in generator mode it flows along the EMF (up the
tether for the baseline prograde orbit with the tether deployed upward) and the force
opposes the motion; in thruster mode the supply drives it against the EMF and the force
accelerates.  Load quantities are ≥ 0 in generator modes (0 otherwise), supply quantities
≥ 0 in thruster modes (0 otherwise).  With no current flowing, load voltage and load
resistance are reported as 0 (the load is disconnected).

Contactor generator at maximum power (eqs 140–141b): P(I) = I [V_ind − V_loss(I)] is
strictly concave for I ≥ I_ia0 (I ΔV_A, I ΔV_C and I² R are convex), so a bounded 1-D
Brent maximization on [I_ia0, I_hi] (I_hi: the anode drop alone reaches V_ind, beyond the
short-circuit current I_sc) finds the unique optimum; the optimality condition is eq. 141b
R_L = dV_loss/dI (checked in the tests).  A power target below the maximum (generator upper
limit) is met on the high-efficiency side, the root with I < I_opt.  The limited-generator
control law of §14.2 (FLAGs K1–K3) and the thruster modes of §14.3 (FLAG K4) are below; the
bare-wire cases call :mod:`components.models.bare`.

Validity flags: every solver returns an :class:`OperatingPoint` whose ``flags`` is a
bitmask of the ``FLAG_*`` constants below (the tether's ``validity_code``).

Plain float math and a hand-written Brent maximizer: a contactor maximum-power solve takes
about 0.025 ms (eq. 24) to 0.04 ms (eq. 59a) here (docs/tether.md; the requirement is 0.3 ms),
about 0.005 ms with the compiled kernel (components/kernels/tether.pyx: the same operations,
bit-identical, for the search, the anode terms of :meth:`ContactorCircuit._point` and
:func:`tether_geometry`; the pure functions stay the reference).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import NamedTuple, TypeVar

from components import kernels
from components.constants import OMEGA_EARTH_SIDEREAL
from components.models import bare
from components.models.cathode import CathodeModel, IdealCathode
from components.models.contactor import ContactorAnode
from components.models.lazy_scipy import brentq

T = TypeVar("T")

#: the compiled maximum-power search and anode terms (components/kernels/tether.pyx), or None: pure path
_K = kernels.load("tether")

# --------------------------------------------------------------------------------------
# Validity bits (the tether's ``validity_code``)
# --------------------------------------------------------------------------------------

#: ᾱ = a0/λ_n0 above the validity limit of the eq. 59a expansion (severe).
FLAG_ALPHA_BAR = 1 << 0
#: No operating point: a generator cannot deliver power (V_ind ≤ losses at I_ia0), or a bare
#: solve found none; the current is 0.  Physically valid, not severe.
FLAG_NO_OPERATING_POINT = 1 << 1
#: The requested current (power/thrust target) lies below I_ia0 and was clipped to I = I_ia0.
FLAG_ION_CURRENT_CLIPPED = 1 << 2
#: Radiation-impedance fit clamped (x outside its range or Z_I < 0, FLAG Z3).
FLAG_IMPEDANCE_CLAMPED = 1 << 3
#: Cathode guard: n_e0 ≤ n_e∞ at I > 0, the cathode drop was clamped to 0 (FLAG C1).
FLAG_CATHODE_GUARD = 1 << 4
#: Thruster off: supply voltage below the minimum V_PS(I_ia0), or a zero set point.
FLAG_THRUSTER_OFF = 1 << 5
#: Eq. 59a guard active at the operating point (k1 ψ^½ − k2 ≤ 0, FLAG N5).
FLAG_ANODE_GUARD = 1 << 6
#: Limited generator: I_ia0 ramped to its cap and P_max is still below the lower limit (FLAG K1).
FLAG_ION_CURRENT_AT_CAP = 1 << 7
#: Generator power clipped to the upper limit on the high-efficiency side (§14.2).
FLAG_POWER_LIMITED = 1 << 8
#: Limited generator: I_ia0 raised above the command to reach the lower limit (§14.2, FLAG K2).
FLAG_ION_CURRENT_RAISED = 1 << 9
#: Bare thruster: tether shortened in 100 m steps to respect the thrust cap (§5.7.2).
FLAG_THRUST_LIMITED = 1 << 10
#: Tether temperature outside the range where the resistivity fit (eq. 85a) is used without comment.
FLAG_TEMPERATURE_RANGE = 1 << 11
#: A numerical solver failed to converge (severe).
FLAG_SOLVER_FAILURE = 1 << 12
#: Bits that make ``model_valid`` false.
SEVERE_FLAGS = FLAG_ALPHA_BAR | FLAG_SOLVER_FAILURE

#: name → bit, in bit order (for documentation and decoding).
VALIDITY_BITS = {
    "alpha_bar_over_limit": FLAG_ALPHA_BAR,
    "no_operating_point": FLAG_NO_OPERATING_POINT,
    "ion_current_clipped": FLAG_ION_CURRENT_CLIPPED,
    "impedance_clamped": FLAG_IMPEDANCE_CLAMPED,
    "cathode_guard": FLAG_CATHODE_GUARD,
    "thruster_off": FLAG_THRUSTER_OFF,
    "anode_guard": FLAG_ANODE_GUARD,
    "ion_current_at_cap": FLAG_ION_CURRENT_AT_CAP,
    "power_limited": FLAG_POWER_LIMITED,
    "ion_current_raised": FLAG_ION_CURRENT_RAISED,
    "thrust_limited": FLAG_THRUST_LIMITED,
    "temperature_out_of_fit": FLAG_TEMPERATURE_RANGE,
    "solver_failure": FLAG_SOLVER_FAILURE,
}


def decode_validity(code: int) -> list[str]:
    """Names of the bits set in a validity code."""
    return [name for name, bit in VALIDITY_BITS.items() if code & bit]


# --------------------------------------------------------------------------------------
# The operating point
# --------------------------------------------------------------------------------------


@dataclass(slots=True)
class OperatingPoint:
    """Electrical operating point of the tether circuit (all magnitudes ≥ 0, SI).

    ``current`` is the load/cathode current (total over the N tethers), ``anode_current``
    the current through the anode/tip contactor (``current`` for a contactor tether, the tip
    current I_A for bare + contactor, 0 for a pure bare tether).
    """

    current: float = 0.0
    anode_current: float = 0.0
    ion_current: float = 0.0  #: I_ia0 emitted by the contactor, A
    anode_drop: float = 0.0  #: ΔV_A (contactor φ0, or the tip potential φ_A of a bare tether), V
    cathode_drop: float = 0.0  #: ΔV_C, V
    impedance_drop: float = 0.0  #: I Z_I, V
    resistive_drop: float = 0.0  #: I R_T (contactor tether), V
    load_power: float = 0.0  #: I² R_L, W (generator)
    load_voltage: float = 0.0  #: I R_L, V (generator)
    load_resistance: float = 0.0  #: R_L, Ω (generator)
    supply_voltage: float = 0.0  #: V_PS, V (thruster)
    supply_power: float = 0.0  #: I V_PS, W (thruster)
    efficiency: float = 0.0  #: model-notes §1
    current_integral: float = 0.0  #: ∫ I dy over all tethers, A·m
    ohmic_heat: float = 0.0  #: I² R_T or ∫ I² dR over all tethers, W
    cloud_radius: float = 0.0  #: contactor cloud radius r1, m
    collecting_length: float = 0.0  #: bare collecting length, m
    effective_length: float = 0.0  #: electrically active length (shortened bare thruster), m
    alpha_bar: float = 0.0  #: ᾱ of the contactor
    p_max_available: float = 0.0  #: maximum load power at the commanded I_ia0, W (generator modes)
    has_operating_point: bool = True
    generator: bool = True  #: generator (force opposes the motion) or thruster
    flags: int = 0
    reason: str = ""


def no_operating_point(
    generator: bool, flags: int = 0, reason: str = "", ion_current: float = 0.0, alpha_bar: float = 0.0
) -> OperatingPoint:
    """The zero-current point (open circuit) with ``has_operating_point`` False."""
    return OperatingPoint(
        ion_current=ion_current,
        alpha_bar=alpha_bar,
        has_operating_point=False,
        generator=generator,
        flags=flags | FLAG_NO_OPERATING_POINT,
        reason=reason,
    )


def idle_point(ion_current: float = 0.0, alpha_bar: float = 0.0) -> OperatingPoint:
    """Open circuit (mode IDLE): I = 0; a valid operating point."""
    return OperatingPoint(ion_current=ion_current, alpha_bar=alpha_bar, generator=True)


# --------------------------------------------------------------------------------------
# Geometry: induced voltage and force (eqs 2b, 3b, 124)
# --------------------------------------------------------------------------------------

VELOCITY_FRAMES = ("inertial", "corotating")


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


class Geometry(NamedTuple):
    """Tether geometry at one instant (vectors in eci); immutable."""

    emf: float  #: signed (v × B)·û_r L, V (> 0: the EMF drives current up the tether)
    u_r: tuple[float, float, float]  #: local vertical (tether direction), unit
    v_hat: tuple[float, float, float]  #: inertial velocity direction, unit
    b: tuple[float, float, float]  #: B, T
    b_perp: float  #: |û_r × B| = B sin θ_LB, T (FLAG K4)
    b_magnitude: float  #: |B|, T
    motional_field: float  #: |(v × B)·û_r|, V/m

    @property
    def induced_voltage(self) -> float:
        """V_ind = |(v × B)·L| (eq. 2b), V."""
        return abs(self.emf)

    def force(self, current_integral: float, generator: bool) -> tuple[float, float, float]:
        """EM force F = (∫I dy) û_I × B (eqs 3b/124; bare FLAG), N, eci.

        û_I is the direction of the current: along the EMF (s û_r, s = sign of the EMF) in
        generator mode, against it in thruster mode.
        """
        s = 1.0 if self.emf >= 0.0 else -1.0
        if not generator:
            s = -s
        c = _cross(self.u_r, self.b)
        k = s * current_integral
        return (k * c[0], k * c[1], k * c[2])

    def along_track(self, force: tuple[float, float, float]) -> float:
        """F·v̂, N (> 0 accelerates)."""
        return _dot(force, self.v_hat)


def tether_geometry(
    r_eci,
    v_eci,
    b_eci,
    length: float,
    velocity_frame: str = "inertial",
    earth_rotation_rate: float = OMEGA_EARTH_SIDEREAL,
) -> Geometry:
    """Induced EMF (v × B)·L û_r (eq. 2b, straight radial tether) and the force geometry.

    ``velocity_frame`` = ``inertial`` (default, binding for the thesis, model-notes §1) uses
    the inertial orbital velocity; ``corotating`` uses the velocity relative to the plasma
    co-rotating with the Earth, v − ω_E × r with ω_E = ``earth_rotation_rate`` ẑ.

    The compiled kernel (components/kernels/tether.pyx ``geometry``, the same operations) when
    built and the vectors are made of floats; else the pure code below, the reference.
    """
    if _K is not None and velocity_frame in VELOCITY_FRAMES:
        fields = _K.geometry(r_eci, v_eci, b_eci, length, velocity_frame == "corotating", earth_rotation_rate)
        if fields is not None:
            return Geometry._make(fields)
    return _tether_geometry(r_eci, v_eci, b_eci, length, velocity_frame, earth_rotation_rate)


def _tether_geometry(r_eci, v_eci, b_eci, length, velocity_frame, earth_rotation_rate) -> Geometry:  # noqa: ANN001
    """:func:`tether_geometry` in pure Python (the reference of the kernel)."""
    rn = math.sqrt(_dot(r_eci, r_eci))
    vn = math.sqrt(_dot(v_eci, v_eci))
    if not rn > 0.0:
        raise ValueError("r_eci is the zero vector: the tether direction is undefined")
    u_r = (r_eci[0] / rn, r_eci[1] / rn, r_eci[2] / rn)
    v_hat = (v_eci[0] / vn, v_eci[1] / vn, v_eci[2] / vn) if vn > 0.0 else (0.0, 0.0, 0.0)
    if velocity_frame == "inertial":
        v = v_eci
    elif velocity_frame == "corotating":
        w = earth_rotation_rate
        v = (v_eci[0] + w * r_eci[1], v_eci[1] - w * r_eci[0], v_eci[2])
    else:
        raise ValueError(f"velocity_frame {velocity_frame!r}: use one of {list(VELOCITY_FRAMES)}")
    b = (float(b_eci[0]), float(b_eci[1]), float(b_eci[2]))
    e_field = _dot(_cross(v, b), u_r)
    urxb = _cross(u_r, b)
    return Geometry(
        emf=e_field * length,
        u_r=u_r,
        v_hat=v_hat,
        b=b,
        b_perp=math.sqrt(_dot(urxb, urxb)),
        b_magnitude=math.sqrt(_dot(b, b)),
        motional_field=abs(e_field),
    )


# --------------------------------------------------------------------------------------
# Contactor circuit
# --------------------------------------------------------------------------------------


def circuit_functions(
    anode: ContactorAnode, cathode, r_total: float, induced_voltage: float
) -> tuple[Callable[[float], float], Callable[[float], float]]:
    """(V_loss(I), P(I)) as closures: V_loss = ΔV_A(I) + ΔV_C(I) + I (Z_I + R_T) and the generator
    load power P = I (V_ind − V_loss(I)) (eqs 4a, 4d), V and W.

    The same floating-point operations in the same order as ``anode.drop(I) + cathode.drop(I) +
    I r_total`` (bit-identical, checked in the tests), with the anode drop from
    :meth:`ContactorAnode.drop_function` and the cathode drop of eqs 82–83 written inline (an
    ideal cathode is the eq. 82 guard that never opens, ΔV_C = 0.0); another cathode object is
    called through its ``drop``.
    """
    anode_drop = anode.drop_function()
    v = induced_voltage
    terms = cathode_terms(cathode)
    if terms is not None:
        ref, te = terms
        log = math.log

        def loss(current: float) -> float:
            return anode_drop(current) + (0.0 if current <= ref else te * log(current / ref)) + current * r_total

        def power(current: float) -> float:
            return current * (
                v - (anode_drop(current) + (0.0 if current <= ref else te * log(current / ref)) + current * r_total)
            )

        return loss, power
    cathode_drop = cathode.drop

    def loss_any(current: float) -> float:
        return anode_drop(current) + cathode_drop(current) + current * r_total

    return loss_any, lambda current: current * (v - loss_any(current))


def cathode_terms(cathode) -> tuple[float, float] | None:  # noqa: ANN001 - any cathode object
    """(α, kT_e/e) of eqs 82–83 (ΔV_C = 0 for I ≤ α, else kT_e/e ln(I/α)) for the two cathode
    models (ideal: α = ∞, the guard never opens), None for another cathode object."""
    if isinstance(cathode, CathodeModel):
        return cathode.reference_current, cathode.electron_temperature
    if isinstance(cathode, IdealCathode):
        return math.inf, 0.0
    return None


class ContactorCircuit:
    """Contactor tether circuit at fixed conditions (eqs 4a–4d).

    Parameters
    ----------
    induced_voltage:
        V_ind, V (≥ 0).
    resistance:
        Effective tether resistance R_T (N parallel tethers: R/N), Ω.
    impedance:
        Radiation impedance Z_I, Ω.
    anode:
        Anode I–V characteristic (eq. 24 / 59a).
    cathode:
        Cathode I–V characteristic (eqs 82–83).
    length:
        Tether length L(T), m (for ∫ I dy = I L).
    """

    __slots__ = (
        "induced_voltage",
        "resistance",
        "impedance",
        "anode",
        "cathode",
        "length",
        "_r_total",
        "_functions",
    )

    def __init__(
        self,
        induced_voltage: float,
        resistance: float,
        impedance: float,
        anode: ContactorAnode,
        cathode: CathodeModel,
        length: float,
    ) -> None:
        self.induced_voltage = float(induced_voltage)
        self.resistance = float(resistance)
        self.impedance = float(impedance)
        self.anode = anode
        self.cathode = cathode
        self.length = float(length)
        self._r_total = self.resistance + self.impedance
        self._functions: tuple[Callable[[float], float], Callable[[float], float]] | None = None

    def _make_functions(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        if self._functions is None:  # made on first use: the compiled search needs neither
            self._functions = circuit_functions(self.anode, self.cathode, self._r_total, self.induced_voltage)
        return self._functions

    @property
    def loss_function(self) -> Callable[[float], float]:
        """:meth:`loss_voltage` as a closure (the solvers' inner loop)."""
        return self._make_functions()[0]

    @property
    def power_function(self) -> Callable[[float], float]:
        """:meth:`load_power` as a closure (the solvers' inner loop)."""
        return self._make_functions()[1]

    @property
    def ion_current(self) -> float:
        return self.anode.ion_current

    def loss_voltage(self, current: float) -> float:
        """ΔV_A + ΔV_C + I (Z_I + R_T), V."""
        return self.loss_function(current)

    def load_power(self, current: float) -> float:
        """Generator load power P(I) = I (V_ind − V_loss(I)), W (eq. 4a)."""
        return self.power_function(current)

    def supply_voltage(self, current: float) -> float:
        """Thruster supply voltage V_PS(I) = V_ind + V_loss(I), V (eq. 4d)."""
        return self.induced_voltage + self.loss_function(current)

    def kernel_args(self) -> tuple | None:
        """P(I)'s parameters for the compiled search (components/kernels/tether.pyx ``max_power``):
        (V_ind, Z_I + R_T, α, kT_e/e, then :meth:`ContactorAnode.drop_factors`); None for a
        cathode object other than the two models (the pure path calls its ``drop``)."""
        terms = cathode_terms(self.cathode)
        if terms is None:
            return None
        return (self.induced_voltage, self._r_total, *terms, *self.anode.drop_factors())

    def optimal_load_resistance(self, current: float, h: float = 1e-6) -> float:
        """R_L of eq. 141b = dV_loss/dI at I (central difference), Ω (FLAG C3 for the cathode term)."""
        return (self.loss_voltage(current + h) - self.loss_voltage(current - h)) / (2.0 * h)

    def _point(self, current: float, flags: int, generator: bool) -> OperatingPoint:
        """The drops and the mode-independent fields of the operating point at current I ≥ I_ia0."""
        i = float(current)
        if _K is None:
            anode_drop, anode_guard = self.anode.drop_and_guard(i)
            cloud_radius = self.anode.cloud_radius(i)
        else:
            anode_drop, anode_guard, cloud_radius = _K.anode_terms(i, *self.anode.drop_factors())
        if i > 0.0 and self.cathode.guard_active(i):
            flags |= FLAG_CATHODE_GUARD
        if anode_guard:
            flags |= FLAG_ANODE_GUARD
        return OperatingPoint(
            current=i,
            anode_current=i,
            ion_current=self.anode.ion_current,
            anode_drop=anode_drop,
            cathode_drop=self.cathode.drop(i),
            impedance_drop=i * self.impedance,
            resistive_drop=i * self.resistance,
            current_integral=i * self.length,
            ohmic_heat=i * i * self.resistance,
            cloud_radius=cloud_radius,
            effective_length=self.length,
            alpha_bar=self.anode.alpha_bar,
            generator=generator,
            flags=flags,
        )

    def generator_point(self, current: float, flags: int = 0) -> OperatingPoint:
        """The generator operating point at current I ≥ I_ia0 (eq. 4a–4c)."""
        pt = self._point(current, flags, True)
        i = pt.current
        v_load = self.induced_voltage - pt.anode_drop - pt.cathode_drop - pt.impedance_drop - pt.resistive_drop
        pt.load_power = i * v_load
        pt.load_voltage = v_load
        pt.load_resistance = v_load / i if i > 0.0 else 0.0
        pt.efficiency = v_load / self.induced_voltage if self.induced_voltage > 0.0 else 0.0
        return pt

    def thruster_point(self, current: float, flags: int = 0) -> OperatingPoint:
        """The thruster operating point at current I ≥ I_ia0 (eq. 4d); η = V_ind/V_PS."""
        pt = self._point(current, flags, False)
        v_ps = self.induced_voltage + pt.anode_drop + pt.cathode_drop + pt.impedance_drop + pt.resistive_drop
        pt.supply_voltage = v_ps
        pt.supply_power = pt.current * v_ps
        pt.efficiency = self.induced_voltage / v_ps if v_ps > 0.0 else 0.0
        return pt

    def upper_current(self, voltage: float) -> float:
        """A current at which V_loss(I) ≥ ``voltage`` (bracket end for the solvers), A."""
        i0 = self.anode.ion_current
        hi = i0 + self.anode.denominator * max(voltage, 1e-300) ** 0.125
        if self._r_total > 0.0:
            hi = min(hi, i0 + voltage / self._r_total)
        hi = max(hi, i0 * (1.0 + 1e-12) + 1e-12)
        loss = self.loss_function
        for _ in range(400):
            if loss(hi) >= voltage:
                return hi
            hi = i0 + 2.0 * (hi - i0)
        raise ValueError(f"no current reaches the loss voltage {voltage} V")  # pragma: no cover


# --------------------------------------------------------------------------------------
# Scalar maximization (Brent: golden section + parabolic interpolation)
# --------------------------------------------------------------------------------------

_GOLD = 0.3819660112501051


def maximize_scalar(
    f: Callable[[float], float], a: float, b: float, xtol: float = 1e-9, rtol: float = 1e-10, maxiter: int = 200
) -> tuple[float, float, bool]:
    """Maximum of a unimodal f on [a, b] by Brent's method; returns (x, f(x), converged).

    The end points are compared at the end, so a maximum on the boundary is found too.
    (``abs`` is written as comparisons, the same values without the calls: the solvers' loop.)
    """
    gold = _GOLD
    x = w = v = a + gold * (b - a)
    fx = fw = fv = -f(x)
    d = e = 0.0
    converged = False
    for _ in range(maxiter):
        m = 0.5 * (a + b)
        tol1 = rtol * (x if x >= 0.0 else -x) + xtol
        tol2 = 2.0 * tol1
        dx = x - m
        if (dx if dx >= 0.0 else -dx) <= tol2 - 0.5 * (b - a):
            converged = True
            break
        if e > tol1 or e < -tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            elif q < 0.0:
                q = -q
            etemp = e
            e = d
            bound = 0.5 * q * etemp
            if (p if p >= 0.0 else -p) >= (bound if bound >= 0.0 else -bound) or p <= q * (a - x) or p >= q * (b - x):
                e = (a - x) if x >= m else (b - x)
                d = gold * e
            else:
                d = p / q
                u = x + d
                if u - a < tol2 or b - u < tol2:
                    d = tol1 if m >= x else -tol1
        else:
            e = (a - x) if x >= m else (b - x)
            d = gold * e
        u = x + d if (d >= tol1 or d <= -tol1) else x + (tol1 if d > 0.0 else -tol1)
        fu = -f(u)
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            v, w, x = w, x, u
            fv, fw, fx = fw, fx, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, w = w, u
                fv, fw = fw, fu
            elif fu <= fv or v == x or v == w:
                v, fv = u, fu
    return x, -fx, converged


# --------------------------------------------------------------------------------------
# Contactor generator
# --------------------------------------------------------------------------------------


def _max_power_search(circuit: ContactorCircuit) -> tuple[float, bool] | None:
    """(I_opt, converged) of the maximum of P(I) on [I_ia0, I_hi], or None when V_ind ≤ V_loss(I_ia0).

    The compiled kernel (``max_power`` of components/kernels/tether.pyx: the same operations,
    bit-identical) when built and the cathode is one of the two models; else, or when the kernel
    finds no bracket end (status −1), the pure path below, the reference (which raises then).
    """
    args = None if _K is None else circuit.kernel_args()
    if args is not None:
        status, i_opt, _, ok = _K.max_power(*args)
        if status >= 0:
            return (i_opt, ok) if status else None
    i0 = circuit.ion_current
    v_ind = circuit.induced_voltage
    if v_ind - circuit.loss_function(i0) <= 0.0:
        return None
    hi = circuit.upper_current(v_ind)
    power = circuit.power_function
    i_opt, p_opt, ok = maximize_scalar(power, i0, hi, xtol=1e-9 * max(1.0, i0))
    if power(i0) >= p_opt:
        i_opt = i0
    return i_opt, ok


def generator_max_power(circuit: ContactorCircuit) -> OperatingPoint:
    """Contactor generator at maximum load power (eqs 140–141b; model-notes §14.1).

    Bounded Brent maximization of P(I) = I [V_ind − V_loss(I)] on [I_ia0, I_hi].  Returns
    the zero-current point (``has_operating_point`` False) when P ≤ 0 for every I ≥ I_ia0.
    ``p_max_available`` of the result is its load power.
    """
    found = _max_power_search(circuit)
    if found is None:
        i0 = circuit.ion_current
        return no_operating_point(
            True, reason="V_ind below the losses at I = I_ia0", ion_current=i0, alpha_bar=circuit.anode.alpha_bar
        )
    i_opt, ok = found
    flags = 0 if ok else FLAG_SOLVER_FAILURE
    pt = circuit.generator_point(i_opt, flags)
    pt.p_max_available = pt.load_power
    return pt


def generator_at_power(
    circuit: ContactorCircuit, power: float, optimum: OperatingPoint | None = None
) -> OperatingPoint:
    """Contactor generator at load power ``power`` on the high-efficiency side (§14.2 step 2).

    The root of P(I) = power with I_ia0 ≤ I ≤ I_opt.  If ``power`` ≥ P_max the maximum-power
    point is returned; if even I = I_ia0 gives more than ``power`` the current is clipped to
    I_ia0 (``FLAG_ION_CURRENT_CLIPPED``, the load power then exceeds the target).
    """
    opt = generator_max_power(circuit) if optimum is None else optimum
    if not opt.has_operating_point or power >= opt.load_power:
        return opt
    i0 = circuit.ion_current
    p0 = circuit.load_power(i0)
    if p0 >= power:
        pt = circuit.generator_point(i0, FLAG_ION_CURRENT_CLIPPED | FLAG_POWER_LIMITED)
    else:
        i = brentq(lambda x: circuit.load_power(x) - power, i0, opt.current, xtol=1e-12, rtol=1e-13)
        pt = circuit.generator_point(i, FLAG_POWER_LIMITED)
    pt.p_max_available = opt.load_power
    pt.flags |= opt.flags & FLAG_SOLVER_FAILURE
    return pt


def generator_at_load(circuit: ContactorCircuit, load_resistance: float) -> OperatingPoint:
    """Contactor generator closed through a fixed load R_L (eq. 4a with V_load = I R_L).

    The root of V_ind − V_loss(I) − I R_L = 0 on [I_ia0, I_hi]; the left side decreases strictly
    (V_loss increases), so the root is unique.  No operating point when even I = I_ia0 needs
    more than V_ind (V_loss(I_ia0) + I_ia0 R_L ≥ V_ind).
    """
    if not load_resistance > 0.0:
        raise ValueError(f"load_resistance = {load_resistance!r} ohm must be > 0")
    i0 = circuit.ion_current
    v_ind = circuit.induced_voltage

    def excess(i: float) -> float:
        return v_ind - circuit.loss_voltage(i) - i * load_resistance

    if excess(i0) <= 0.0:
        return no_operating_point(
            True,
            reason="V_ind below the losses and I_ia0 R_L at I = I_ia0",
            ion_current=i0,
            alpha_bar=circuit.anode.alpha_bar,
        )
    hi = circuit.upper_current(v_ind)
    i = brentq(excess, i0, hi, xtol=1e-12, rtol=1e-13)
    return circuit.generator_point(i)


def ion_current_ramp(
    max_power_at: Callable[[float], tuple[OperatingPoint, T]],
    ion_current_cmd: float,
    ion_current_cap: float,
    power_lower: float,
    ion_current_step: float = 0.1,
) -> tuple[OperatingPoint, T, int, float]:
    """§14.2 step 3 (FLAGs K1, K2): the smallest sufficient I_ia0 for the lower limit.

    ``max_power_at(I_ia0)`` gives the maximum-power point at I_ia0 and a context the caller
    needs afterwards (the circuit, or the clipped bare point).  P_max at the command is
    computed first; if it is below ``power_lower`` (LL > 0) and ``ion_current_cap`` is above
    the command, I_ia0 is raised by ``ion_current_step`` (0.1 A, FLAG K1) until P_max ≥ LL;
    the cap itself is the last candidate (``FLAG_ION_CURRENT_AT_CAP`` if P_max is still below
    LL there).  A cap equal to the command means a fixed I_ia0 (no ramp).  The ramp has no
    memory: it restarts at the command at every call, like the thesis's program.

    Returns (maximum-power point, its context, ramp flags, P_max at the command).
    """
    opt, ctx = max_power_at(ion_current_cmd)
    p_avail = opt.load_power if opt.has_operating_point else 0.0
    flags = 0
    if power_lower > 0.0 and p_avail < power_lower and ion_current_cap > ion_current_cmd:
        k = 0
        while opt.load_power < power_lower or not opt.has_operating_point:
            k += 1
            ion = ion_current_cmd + k * ion_current_step
            if ion >= ion_current_cap - 1e-9 * max(1.0, ion_current_cap):
                ion = ion_current_cap
            opt, ctx = max_power_at(ion)
            flags |= FLAG_ION_CURRENT_RAISED
            if ion >= ion_current_cap:
                if opt.load_power < power_lower:
                    flags |= FLAG_ION_CURRENT_AT_CAP
                break
    return opt, ctx, flags, p_avail


def limited_generator(
    circuit_for: Callable[[float], ContactorCircuit],
    ion_current_cmd: float,
    ion_current_cap: float,
    power_upper: float,
    power_lower: float = 0.0,
    ion_current_step: float = 0.1,
) -> OperatingPoint:
    """Limited-generator control law of §14.2 for a contactor tether (FLAGs K1–K3).

    1. P_max at the commanded I_ia0 (``p_max_available`` of the result).
    2. If P_max < ``power_lower`` (LL > 0): raise I_ia0 by ``ion_current_step`` (0.1 A, FLAG K1)
       up to ``ion_current_cap`` until P_max ≥ LL; the smallest sufficient I_ia0 is used, at
       maximum power (FLAG K2; :func:`ion_current_ramp`).
    3. If P_max > ``power_upper`` (UL): operate at P = UL on the high-efficiency side.
    UL/LL apply to the load power I² R_L (FLAG K3); I ≥ I_ia0 throughout.

    ``circuit_for(I_ia0)`` builds the circuit for a given ion current.
    """

    def max_power_at(ion: float) -> tuple[OperatingPoint, ContactorCircuit]:
        circuit = circuit_for(ion)
        return generator_max_power(circuit), circuit

    opt, circuit, flags, p_avail = ion_current_ramp(
        max_power_at, ion_current_cmd, ion_current_cap, power_lower, ion_current_step
    )
    pt = generator_at_power(circuit, power_upper, opt) if opt.has_operating_point else opt
    if pt is opt:
        pt = replace(opt)
    pt.flags |= flags
    pt.p_max_available = p_avail
    return pt


# --------------------------------------------------------------------------------------
# Contactor thruster (eq. 4d, §14.3)
# --------------------------------------------------------------------------------------


def thruster_off(circuit: ContactorCircuit, reason: str) -> OperatingPoint:
    """Thruster switched off: I = 0 (a valid operating point, ``FLAG_THRUSTER_OFF``)."""
    return OperatingPoint(
        ion_current=circuit.ion_current,
        alpha_bar=circuit.anode.alpha_bar,
        effective_length=circuit.length,
        generator=False,
        flags=FLAG_THRUSTER_OFF,
        reason=reason,
    )


def thruster_at_current(circuit: ContactorCircuit, current: float) -> OperatingPoint:
    """Constant-current thruster: V_PS = V_ind + V_loss(I) (eq. 4d).

    I ≤ 0 switches the thruster off; 0 < I < I_ia0 is clipped to I_ia0 (I_e ≥ 0).
    """
    if current <= 0.0:
        return thruster_off(circuit, "current set point ≤ 0")
    if current < circuit.ion_current:
        return circuit.thruster_point(circuit.ion_current, FLAG_ION_CURRENT_CLIPPED)
    return circuit.thruster_point(current)


def thruster_at_voltage(circuit: ContactorCircuit, voltage: float) -> OperatingPoint:
    """Constant-voltage thruster: solve V_PS(I) = V_sup (eq. 4d, monotone in I).

    Off (I = 0, ``FLAG_THRUSTER_OFF``) when V_sup is below the minimum V_PS(I_ia0) =
    V_ind + ΔV_C(I_ia0) + I_ia0 (Z_I + R_T) (the thesis: "if the supply voltage is too low
    ... the thruster is turned off").
    """
    i0 = circuit.ion_current
    v_min = circuit.supply_voltage(i0)
    if voltage < v_min:
        return thruster_off(circuit, f"supply voltage {voltage:.1f} V below the minimum {v_min:.1f} V")
    target = voltage - circuit.induced_voltage
    hi = circuit.upper_current(target)
    i = brentq(lambda x: circuit.supply_voltage(x) - voltage, i0, hi, xtol=1e-12, rtol=1e-13)
    return circuit.thruster_point(i)


def thruster_at_power(circuit: ContactorCircuit, power: float) -> OperatingPoint:
    """Constant-power thruster: solve I V_PS(I) = P (§14.3; V_PS monotone, bracketed root).

    P ≤ 0 switches the thruster off; a P below I_ia0 V_PS(I_ia0) is clipped to I = I_ia0.
    """
    if power <= 0.0:
        return thruster_off(circuit, "power set point ≤ 0")
    i0 = circuit.ion_current
    p_min = i0 * circuit.supply_voltage(i0)
    if power <= p_min:
        return circuit.thruster_point(i0, FLAG_ION_CURRENT_CLIPPED if power < p_min else 0)
    hi = max(2.0 * i0, power / max(circuit.induced_voltage, 1.0))
    while hi * circuit.supply_voltage(hi) < power:
        hi *= 2.0
    i = brentq(lambda x: x * circuit.supply_voltage(x) - power, i0, hi, xtol=1e-12, rtol=1e-13)
    return circuit.thruster_point(i)


def thruster_at_thrust(circuit: ContactorCircuit, thrust: float, b_perp: float) -> OperatingPoint:
    """Constant-thrust thruster: I = F/(L B sin θ_LB), then V_PS (§14.3, FLAG K4: the magnitude).

    ``b_perp`` = |û_r × B| = B sin θ_LB.  No operating point if B⊥ = 0 and F > 0.
    """
    if thrust <= 0.0:
        return thruster_off(circuit, "thrust set point ≤ 0")
    if not b_perp > 0.0:
        return no_operating_point(False, reason="B parallel to the tether: no thrust possible")
    return thruster_at_current(circuit, thrust / (circuit.length * b_perp))


# --------------------------------------------------------------------------------------
# Bare tethers (components.models.bare, model-notes §5)
# --------------------------------------------------------------------------------------


def from_bare_point(bp, *, generator: bool, contactor: ContactorAnode | None = None, flags: int = 0) -> OperatingPoint:
    """Convert a :class:`components.models.bare.BarePoint` into an :class:`OperatingPoint`.

    An invalid bare point becomes the zero-current point (``has_operating_point`` False) with
    ``FLAG_NO_OPERATING_POINT``.
    """
    ion = contactor.ion_current if contactor is not None else 0.0
    ab = contactor.alpha_bar if contactor is not None else 0.0
    if not bp.valid:
        return no_operating_point(generator, flags, reason=str(bp.reason), ion_current=ion, alpha_bar=ab)
    i = float(bp.current)
    i_a = float(bp.anode_current)
    if contactor is not None and i_a > 0.0:
        if contactor.guard_active(i_a):
            flags |= FLAG_ANODE_GUARD
    return OperatingPoint(
        current=i,
        anode_current=i_a,
        ion_current=ion,
        anode_drop=float(bp.tip_potential),
        cathode_drop=float(bp.cathode_drop),
        impedance_drop=float(bp.impedance_drop),
        resistive_drop=0.0,
        load_power=float(bp.load_power) if generator else 0.0,
        load_voltage=float(bp.load_voltage) if generator else 0.0,
        load_resistance=float(bp.load_resistance) if generator else 0.0,
        supply_voltage=0.0 if generator else float(bp.supply_voltage),
        supply_power=0.0 if generator else float(bp.supply_power),
        efficiency=float(bp.efficiency),
        current_integral=float(bp.current_length_integral),
        ohmic_heat=float(bp.ohmic_heat),
        cloud_radius=contactor.cloud_radius(i_a) if contactor is not None else 0.0,
        collecting_length=float(bp.collecting_length),
        effective_length=float(bp.effective_length),
        alpha_bar=ab,
        generator=generator,
        flags=flags,
        reason=str(bp.reason),
    )


def bare_generator_point(
    *,
    induced_voltage: float,
    length: float,
    scales,
    cathode: CathodeModel,
    impedance: float,
    n_tethers: int = 1,
    contactor: ContactorAnode | None = None,
    power_upper: float | None = None,
    power_lower: float = 0.0,
    ion_current_cap: float | None = None,
    ion_current_step: float = 0.1,
    ion_mass_ratio: float = 0.0,
    load_resistance: float | None = None,
) -> OperatingPoint:
    """Bare (or bare + tip contactor) generator at maximum power, clipped to ``power_upper``,
    or closed through the fixed load ``load_resistance`` (Ω).

    Maximum power over the tip potential ϕ_A (model-notes §5.2/5.3, §14.1); with an upper
    limit the root with the smaller ϕ_A (higher efficiency) is used (§14.2 step 2).  With a tip
    ``contactor`` (emitting the commanded I_ia0) and ``ion_current_cap`` above it, a maximum
    power below ``power_lower`` (LL > 0) raises I_ia0 in ``ion_current_step`` steps up to the
    cap (§14.2 step 3, FLAGs K1, K2: :func:`ion_current_ramp`, the smallest sufficient I_ia0 at
    maximum power clipped to UL).  The pure bare tether and the poor contactor at a fixed
    I_ia0 (cap = command, or no cap) have only the upper limit (§14.2 step 5).
    ``p_max_available`` is the maximum power at the commanded I_ia0.  FLAG B2: the
    tip-contactor current is part of the load current, so it enters the cathode and impedance
    drops (done inside :mod:`components.models.bare`).  ``ion_mass_ratio`` = √(m_e/m_i) > 0
    adds the OML ion collection of the negative part (FLAG B9; 0: neglected, the thesis).
    With ``load_resistance`` the point is the ϕ_A with V_load = R_L I_L
    (:meth:`components.models.bare.BareGenerator.at_load_resistance`; no limits, no ramp,
    ``p_max_available`` = 0).
    """
    i0 = contactor.ion_current if contactor is not None else 0.0
    # a fixed I_ia0 (no ramp): the pure bare tether, or no cap given
    cap = ion_current_cap if contactor is not None and ion_current_cap is not None else i0

    def problem_with(anode: ContactorAnode | None) -> bare.BareGenerator:
        return bare.generator_problem(
            induced_voltage=induced_voltage,
            length=length,
            scales=scales,
            cathode_drop=cathode.drop,
            impedance=impedance,
            n_tethers=n_tethers,
            contactor_current=anode.current_at_drop if anode is not None else None,
            ion_mass_ratio=ion_mass_ratio,
        )

    def max_power_at(ion: float) -> tuple[OperatingPoint, tuple]:
        """The maximum at I_ia0 = ``ion``; context: (the UL-clipped bare point or None, the anode)."""
        anode = contactor if ion == i0 else contactor.with_ion_current(ion)
        best, clipped = problem_with(anode).limited(power_upper)
        return from_bare_point(best, generator=True, contactor=anode), (clipped if clipped is not best else None, anode)

    if load_resistance is not None:
        fixed = problem_with(contactor).at_load_resistance(load_resistance)
        pt, flags, p_avail = from_bare_point(fixed, generator=True, contactor=contactor), 0, 0.0
    else:
        opt, (clipped, anode), flags, p_avail = ion_current_ramp(max_power_at, i0, cap, power_lower, ion_current_step)
        pt = (
            opt
            if clipped is None
            else from_bare_point(clipped, generator=True, contactor=anode, flags=FLAG_POWER_LIMITED)
        )
    pt.flags |= flags
    if pt.current > 0.0 and cathode.guard_active(pt.current):
        pt.flags |= FLAG_CATHODE_GUARD
    pt.p_max_available = p_avail
    return pt


def bare_thruster_point(
    *,
    induced_voltage: float,
    length: float,
    bare_length: float,
    scales,
    cathode: CathodeModel,
    impedance: float,
    b_perp: float,
    n_tethers: int = 1,
    thrust_cap: float | None = None,
    shorten_step: float = 100.0,
) -> OperatingPoint:
    """Partly insulated bare thruster at φ_A = 0 with the 100 m shortening thrust cap (§5.4, §5.7.2)."""
    bp = bare.bare_thruster(
        induced_voltage=induced_voltage,
        length=length,
        bare_length=bare_length,
        scales=scales,
        cathode_drop=cathode.drop,
        impedance=impedance,
        magnetic_field_perp=b_perp,
        n_tethers=n_tethers,
        thrust_cap=thrust_cap,
        shorten_step=shorten_step,
    )
    pt = from_bare_point(bp, generator=False)
    if pt.has_operating_point and pt.effective_length < length * (1.0 - 1e-12):
        pt.flags |= FLAG_THRUST_LIMITED
    if pt.current > 0.0 and cathode.guard_active(pt.current):
        pt.flags |= FLAG_CATHODE_GUARD
    return pt
