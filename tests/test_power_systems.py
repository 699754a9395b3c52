"""Solar array + battery and solar array + FCE power systems (eqs 114–118, FLAGs P1–P4, model-notes §11.3).

The sizing helpers live in :mod:`edtsim.analysis` (one copy); these tests check them and the
``edtsim analyze power-systems`` table built on them against hand-computed values.
"""

from __future__ import annotations

import json

import pytest

from edtsim import sizing as an
from edtsim.static_analyses import load_summary, power_systems_table, tether_from_summary

#: A mixed-mode summary.json with the fields of docs/analysis.md (values of a short mixed run).
MIXED_SUMMARY = {
    "category": "mixed",
    "power": {"delivered_W": 19379.6},
    "mass": {
        "tether_kg": 169.65,
        "regulator_kg": 181.73,
        "battery_kg": 0.26,
        "anode_contactor_kg": 57.16,
        "cathode_kg": 44.87,
        "misc_kg": 100.0,
        "solar_array_kg": 739.03,
        "total_kg": 1292.70,
    },
    "mixed": {"thrust_power_W": 10000.0, "load_power_W": 19379.6, "solar_array_power_W": 30288.25},
}


def rows_by_system(table, power_kw):
    return {r["system"]: r for r in table.rows if r["power_kW"] == pytest.approx(power_kw)}


def test_fuel_cell_consumption_eq_118():
    """(P/ΔG)(0.018 kg/mol)(V_oc/V) per kW and day: 1000/228000 × 0.018/0.7 × 86400 = 9.744 ≈ 9.7 (FLAG P2)."""
    assert an.fuel_cell_kg_per_kw_day() == pytest.approx(9.7444, abs=1e-4)
    assert an.fuel_cell_kg_per_kw_day() == pytest.approx(9.7, rel=0.005)


def test_solar_array_specific_power_flag_p3():
    assert an.SOLAR_ARRAY_SPECIFIC_POWER == pytest.approx(40.98, abs=0.005)  # 12.5 kW / 305 kg
    assert an.solar_array_mass(12.5e3) == pytest.approx(305.0, rel=1e-12)


def test_solar_battery_system_hand_computed():
    """20 kW: E = 20×(35/60)/0.9 = 12.963 kWh; charging 14.141 kW; P_SA = 34.141/0.97 = 35.197 kW;
    SA 858.82 kg, battery 20 kW × 35 min/(50 Wh/kg) = 233.33 kg, regulator 6 × 35.197 = 211.18 kg."""
    t = power_systems_table([20e3])
    r = rows_by_system(t, 20.0)["SA + battery"]
    assert r["solar_array_power_eol_kW"] == pytest.approx(35.1973, abs=1e-4)
    assert r["solar_array_kg"] == pytest.approx(858.815, abs=1e-3)
    assert r["storage_kg"] == pytest.approx(233.333, abs=1e-3)
    assert r["regulator_kg"] == pytest.approx(211.184, abs=1e-3)
    assert r["total_kg"] == pytest.approx(1303.332, abs=1e-3)
    assert r["specific_power_W_per_kg"] == pytest.approx(20e3 / 1303.332, rel=1e-6)
    # eqs 116-117: P_BOL = P_EOL/η_s/(1 − φ_D), A = P_BOL/1353
    assert r["solar_array_area_m2"] == pytest.approx(35197.33 / 0.145 / 0.97 / 1353.0, rel=1e-6)


def test_solar_fce_system_hand_computed():
    """20 kW, η_CR = 0.69 (FLAG P4): E = 16.908 kWh, charging 18.445 kW, P_SA = 39.634 kW; SA 967.08,
    regulator 237.81, fuel cell 200, electrolyser 9 × 18.445 = 166.01, reactants 1.15 × 4.737 = 5.447 kg."""
    b = an.solar_fuel_cell_system_mass(20e3)
    assert b["charging_power_W"] == pytest.approx(18445.32, abs=0.01)
    assert b["solar_array_power_eol_W"] == pytest.approx(39634.35, abs=0.01)
    assert b["solar_array_kg"] == pytest.approx(967.078, abs=1e-3)
    assert b["regulator_kg"] == pytest.approx(237.806, abs=1e-3)
    assert b["fuel_cell_kg"] == pytest.approx(200.0, abs=1e-9)
    assert b["electrolyzer_kg"] == pytest.approx(166.008, abs=1e-3)
    assert b["reactant_kg"] == pytest.approx(20e3 / 228e3 * 0.018 / 0.7 * 2100.0, rel=1e-12)
    assert b["reactant_and_tankage_kg"] == pytest.approx(5.4474, abs=1e-4)
    r = rows_by_system(power_systems_table([20e3]), 20.0)["SA + FCE"]
    assert r["storage_kg"] == pytest.approx(200.0 + 166.008 + 5.4474, abs=1e-3)
    assert r["total_kg"] == pytest.approx(1576.340, abs=1e-3)


def test_structure_flag_p3_masses_scale_with_power():
    """Every term is proportional to P: 65.167 kg/kW (battery system) and 78.817 kg/kW (FCE system)."""
    t = power_systems_table([10e3, 25e3])
    for p in (10.0, 25.0):
        rows = rows_by_system(t, p)
        assert rows["SA + battery"]["total_kg"] == pytest.approx(65.16662 * p, rel=1e-6)
        assert rows["SA + FCE"]["total_kg"] == pytest.approx(78.81698 * p, rel=1e-6)
        for r in rows.values():
            assert r["total_kg"] == pytest.approx(r["solar_array_kg"] + r["regulator_kg"] + r["storage_kg"], rel=1e-14)
            assert r["mass_vs_tether"] is None


def test_comparison_with_a_mixed_mode_tether():
    t = power_systems_table([20e3], MIXED_SUMMARY)
    rows = rows_by_system(t, 19.3796)
    teth = rows["tether (mixed)"]
    assert teth["total_kg"] == 1292.70
    assert teth["solar_array_kg"] == 739.03
    assert teth["tether_hardware_kg"] == pytest.approx(1292.70 - 739.03 - 181.73 - 0.26, rel=1e-12)
    assert teth["specific_power_W_per_kg"] == pytest.approx(19379.6 / 1292.70, rel=1e-12)
    assert teth["solar_array_power_eol_kW"] == pytest.approx(30.28825, rel=1e-9)
    batt = rows["SA + battery"]
    assert batt["total_kg"] == pytest.approx(65.16662 * 19.3796, rel=1e-6)
    assert batt["mass_vs_tether"] == pytest.approx(batt["total_kg"] / 1292.70, rel=1e-12)
    assert rows["SA + FCE"]["mass_vs_tether"] == pytest.approx(78.81698 * 19.3796 / 1292.70, rel=1e-6)
    assert len(rows_by_system(t, 20.0)) == 2


def test_generator_summary_uses_delivered_power():
    gen = {"category": "generator", "power": {"delivered_W": 18e3}, "mass": {"total_kg": 900.0}, "mixed": None}
    assert tether_from_summary(gen)["power_W"] == 18e3
    assert tether_from_summary(gen)["power_field"] == "power.delivered_W"


def test_bad_summaries_name_the_field(tmp_path):
    thruster = {"category": "thruster", "power": {"delivered_W": None}, "mass": {"total_kg": 700.0}, "mixed": None}
    with pytest.raises(an.AnalysisError, match="power.delivered_W"):
        tether_from_summary(thruster)
    no_mass = {"category": "mixed", "mixed": {"load_power_W": 19e3}, "mass": {"total_kg": None}}
    with pytest.raises(an.AnalysisError, match="mass.total_kg"):
        tether_from_summary(no_mass)
    with pytest.raises(an.AnalysisError, match="no such file"):
        load_summary(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    with pytest.raises(an.AnalysisError, match="JSON"):
        load_summary(bad)
    good = tmp_path / "summary.json"
    good.write_text(json.dumps(MIXED_SUMMARY), encoding="utf-8")
    assert load_summary(good) == MIXED_SUMMARY
    with pytest.raises(an.AnalysisError, match="power"):
        power_systems_table([-5e3])


def test_flag_p4_eta_cr_sensitivity():
    """η_CR = 0.6 instead of 0.69: E = 19.444 kWh, charging 21.212 kW, P_SA = 42.487 kW → 1687.95 kg."""
    r = rows_by_system(power_systems_table([20e3], eta_cr_fce=0.6), 20.0)
    assert r["SA + FCE"]["solar_array_power_eol_kW"] == pytest.approx(42.4867, abs=1e-4)
    assert r["SA + FCE"]["total_kg"] == pytest.approx(1687.953, abs=1e-3)
    assert r["SA + battery"]["total_kg"] == pytest.approx(1303.332, abs=1e-3)  # unchanged
