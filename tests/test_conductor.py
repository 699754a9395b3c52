"""Tether conductor (eq. 85a,b, §2.5.1–2.5.3)."""

from __future__ import annotations

import math

import pytest

from components.models.conductor import Conductor, conducting_area, length_at_temperature, resistivity


@pytest.mark.parametrize("t, r", [(200.0, 99.1), (273.15, 168.5), (300.0, 197.9)])
def test_resistance_reference(t, r):
    assert Conductor().resistance(t) == pytest.approx(r, abs=0.06)


def test_mass_reference():
    assert Conductor().mass == pytest.approx(169.6, abs=0.05)


def test_length_expansion_flag_m1():
    assert length_at_temperature(20e3, 273.15) == 20e3
    assert length_at_temperature(20e3, 200.0) == pytest.approx(20e3 * (1 - 12.9e-6 * 73.15), rel=1e-15)


def test_resistivity_fit_and_clamp():
    assert resistivity(200.0) == pytest.approx((-0.1497 + 3.8885e-3 * 200 + 2.3237e-5 * 4e4) * 1e-8, rel=1e-14)
    assert resistivity(20.0) == 0.0


def test_hollow_and_parallel():
    solid = Conductor()
    hollow = Conductor(diameter=4e-3, hollow_inner_diameter=2 * math.sqrt(3) * 1e-3)  # same area as 2 mm solid
    assert hollow.area == pytest.approx(solid.area, rel=1e-12)
    assert hollow.resistance(250.0) == pytest.approx(solid.resistance(250.0), rel=1e-12)
    assert conducting_area(4e-3, 2e-3) == pytest.approx(math.pi * (4e-6 - 1e-6), rel=1e-15)
    four = Conductor(n_tethers=4)
    assert four.resistance(200.0) == pytest.approx(solid.resistance(200.0) / 4, rel=1e-15)
    assert four.mass == pytest.approx(4 * solid.mass, rel=1e-15)


def test_superconducting():
    sc = Conductor(superconducting=True)
    assert sc.resistance(200.0) == 0.0
    assert math.isinf(sc.conductivity(200.0))
    assert sc.mass == Conductor().mass


@pytest.mark.parametrize(
    "cond",
    [
        Conductor(),
        Conductor(length0=15e3, diameter=3e-3, hollow_inner_diameter=1e-3, n_tethers=3, cte=20e-6),
        Conductor(superconducting=True, n_tethers=2),
    ],
    ids=["baseline", "hollow-3", "superconducting"],
)
def test_resistance_function_is_resistance_bit_for_bit(cond):
    """The closure of the temperature integration's RK4 stages gives exactly :meth:`Conductor.resistance`
    (eq. 85a,b), the clamp of the fit below 32.3 K included."""
    fast = cond.resistance_function()
    for t in (1.0, 20.0, 32.3, 100.0, 173.15, 200.0, 273.15, 299.999, 450.0, 900.0, 250, 0.0):
        assert fast(t) == cond.resistance(t)
