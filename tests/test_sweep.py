"""Sweeps on Dask, the cache, failing points, sweep files and fixed-condition studies
(edtsim/sweep.py, edtsim/fixed_condition.py)."""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import pandas as pd
import pytest
import yaml
from scipy import constants

from edtsim.cli import main as cli_main
from edtsim.fixed_condition import evaluate, fixed_condition_from_dict
from edtsim.scenario import ScenarioError
from edtsim.sweep import (
    OK,
    SweepError,
    execute,
    library_dir,
    load_sweep,
    point_count,
    run_sweep,
    sweep_files,
    sweep_from_dict,
    sweep_items,
)
from edtsim.sweep.execution import WORKER_DIED

REPO = Path(__file__).resolve().parent.parent
SWEEPS = REPO / "scenarios" / "thesis" / "sweeps"

SHORT_BASE = {
    "name": "short-base",
    "start": "1980-04-15T00:00:00Z",
    "duration_s": 600,
    "dt_s": 60,
    "record": False,
    "environment": {"ionosphere_model": "constant", "n_e_constant": 5.0e11},
    "controller": {"strategy": "max_power", "ion_current": 1.0, "ion_current_cap": 3.0},
}


def _write(path: Path, raw) -> Path:
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


# --- fixed-condition studies: model-notes §3 and §5.4 reference values -------------------------

FIG21 = {
    "fixed_condition": {"induced_voltage_V": 4500, "j_e_sat": 0.005, "electron_temperature_K": 1500, "b_field": 3e-5},
    "controller": {"strategy": "max_power", "ion_current": 1.0, "ion_current_cap": 10.0},
    "tether": {"initial_temperature_K": 200, "ionization_fraction": 1.0},
}


def test_fixed_condition_reproduces_the_fig21_reference_values():
    """model-notes §3: 27.3 kW, 8.1 A, φ0 = 279 V, 30 m at I_ia0 = 1, f = 1; R_T = 99 Ω at 200 K."""
    r = evaluate(fixed_condition_from_dict(FIG21))
    p = r["operating_point"]
    assert p["induced_voltage"] == pytest.approx(4500.0, rel=1e-12)  # the imposed V_ind (eq. 2b geometry)
    assert p["resistance"] == pytest.approx(99.0, abs=0.5)
    assert p["load_power"] == pytest.approx(27.3e3, abs=0.05e3)
    assert p["current"] == pytest.approx(8.1, abs=0.01)
    assert p["anode_drop"] == pytest.approx(279.0, abs=0.5)
    assert r["cloud_diameter_m"] == pytest.approx(30.0, abs=0.1)
    e, k, m_e = constants.e, constants.k, constants.m_e
    assert r["conditions"]["n_e_m3"] == pytest.approx(0.005 / (e * math.sqrt(k * 1500 / (2 * math.pi * m_e))))  # 10e
    # f = 0.5: 30.9 kW, 9.66 A, φ0 = 290 V, ᾱ = 0.030, "about a quarter" of the neutrals ionized
    r = evaluate(fixed_condition_from_dict(FIG21, ["tether.ionization_fraction=0.5"]))
    p = r["operating_point"]
    assert (p["load_power"], p["current"], p["anode_drop"]) == (
        pytest.approx(30.9e3, abs=0.05e3),
        pytest.approx(9.66, abs=0.01),
        pytest.approx(290.0, abs=0.5),
    )
    assert p["alpha_bar"] == pytest.approx(0.030, abs=5e-4)
    assert r["ionized_neutral_fraction"] == pytest.approx(0.26, abs=0.01)


def test_fig21_sweep_file_table_and_ordering(tmp_path):
    """The shipped Fig. 21 sweep: 39.1 kW at 2 A; f = 0.25 at 1 A 'does not quite reach' it (38.6 kW)."""
    res = run_sweep(
        load_sweep(SWEEPS / "fig21-ion-current-ionization-fixed.yaml"), tmp_path, serial=True, progress=False
    )
    t = res.table
    assert len(t) == 35 and (t["status"] == OK).all()

    def at(ion, f):
        row = t[(t["controller.ion_current"] == ion) & (t["tether.ionization_fraction"] == f)]
        assert len(row) == 1
        return row.iloc[0]

    assert at(1, 1.0)["load_power_kW"] == pytest.approx(27.3, abs=0.05)
    assert at(2, 1.0)["load_power_kW"] == pytest.approx(39.1, abs=0.05)
    assert at(1, 0.25)["load_power_kW"] == pytest.approx(38.6, abs=0.05)
    assert at(1, 0.25)["load_power_kW"] < at(2, 1.0)["load_power_kW"]
    assert {p.name for p in res.files} >= {"results.csv", "results.parquet", "fig21a-power.png", "fig21b-cloud.png"}
    back = pd.read_parquet(tmp_path / "results.parquet")
    assert list(back["load_power_kW"]) == pytest.approx(list(t["load_power_kW"]))


def test_fixed_condition_bare_thruster_reference():
    """model-notes §5.4 (Fig. 5a conditions): L_b = 2 km → 2.55 A, V_BAT = 4275 V, 10.9 kW, η = 0.88."""
    raw = {
        "fixed_condition": {"induced_voltage_V": 4000, "n_e": 5e11},
        "controller": {"strategy": "bare_thruster"},
        "tether": {"anode_model": "bare", "bare_length_km": 2},
    }
    p = evaluate(fixed_condition_from_dict(raw))["operating_point"]
    assert p["current"] == pytest.approx(2.55, abs=0.01)
    assert p["supply_voltage"] == pytest.approx(4275.0, abs=2.0)
    assert p["supply_power"] == pytest.approx(10.9e3, abs=0.05e3)
    assert p["efficiency"] == pytest.approx(0.88, abs=0.005)


def test_fixed_condition_needs_a_plasma():
    raw = {"fixed_condition": {"induced_voltage_V": 4500}, "controller": {}, "tether": {}}
    with pytest.raises(ScenarioError, match="give j_e_sat > 0"):
        fixed_condition_from_dict(raw)


# --- Dask: two points, a failing point, the cache ----------------------------------------------


def test_two_point_sweep_on_a_local_dask_cluster_then_the_cache(tmp_path):
    base = _write(tmp_path / "base.yaml", SHORT_BASE)
    sweep_path = _write(
        tmp_path / "sweep.yaml",
        {
            "name": "two-points",
            "base": "base.yaml",
            "points": [
                {"controller.ion_current": 1.0},
                {"controller.ion_current": 2.0},
                {"controller.strategy": "bare_thruster"},  # contactor tether: refused at load time
                {"tether.bare_length_km": 50},  # > length: fails at load time, never runs
            ],
            "figures": [{"name": "power", "x": "controller.ion_current", "y": "power.mean_load_W"}],
        },
    )
    assert base.exists()
    out = tmp_path / "out"
    res = run_sweep(load_sweep(sweep_path), out, workers=2, progress=False)
    t = res.table
    assert list(t["status"]) == ["ok", "ok", "failed", "failed"]
    assert res.report.ran == 2 and res.report.cached == 0 and res.report.failed == 2
    assert "BARE_THRUSTER" in t.loc[2, "error"] and "cannot run" in t.loc[2, "error"]
    assert "tether.bare_length" in t.loc[3, "error"]
    # the table has the point keys and every flattened summary field
    for col in ("point", "controller.ion_current", "scenario_digest", "power.mean_load_W", "run.wall_time_s"):
        assert col in t.columns
    assert 0 < t.loc[0, "power.mean_load_W"] < t.loc[1, "power.mean_load_W"]  # 2 A collects more (Fig. 21)
    assert t.loc[0, "ion_current.mean_A"] == 1.0 and t.loc[1, "ion_current.mean_A"] == 2.0
    csv = pd.read_csv(out / "results.csv")
    assert list(csv["status"]) == list(t["status"]) and (out / "power.png").stat().st_size > 0
    assert sorted(p.stem for p in (out / "cache").glob("*.json")) == sorted(t.loc[:1, "scenario_digest"])

    # re-run: both finished points come from the cache; nothing runs again
    calls = []

    def spy(kind, scenario, run_dir=None):
        calls.append(scenario.digest())
        return execute(kind, scenario, run_dir)

    again = run_sweep(load_sweep(sweep_path), out, serial=True, progress=False, executor=spy)
    assert calls == []
    assert list(again.table["cached"]) == [True, True, False, False]
    assert list(again.table["power.mean_load_W"][:2]) == list(t["power.mean_load_W"][:2])

    # a point whose run failed is not cached: the next run tries it again (and only it)
    def fail_second(kind, scenario, run_dir=None):
        calls.append(scenario.digest())
        if scenario.digest() == t.loc[1, "scenario_digest"]:
            return {"status": "failed", "summary": None, "error": "RunError: boom", "wall_time_s": 0.0}
        return execute(kind, scenario, run_dir)

    fresh = tmp_path / "fresh"
    first = run_sweep(load_sweep(sweep_path), fresh, serial=True, progress=False, executor=fail_second)
    assert list(first.table["status"]) == ["ok", "failed", "failed", "failed"]
    calls.clear()
    run_sweep(load_sweep(sweep_path), fresh, serial=True, progress=False, executor=spy)
    assert calls == [t.loc[1, "scenario_digest"]]


# --- sweep files ------------------------------------------------------------------------------


def _die_for(digest, kind, scenario, run_dir=None):
    """A sweep executor whose worker process dies on the point ``digest`` (as if killed)."""
    if scenario.digest() == digest:
        os._exit(3)
    return execute(kind, scenario, run_dir)


def test_a_point_that_kills_its_worker_fails_alone_and_the_others_go_on(tmp_path):
    """Local workers: the point whose worker dies is failed (after a run of its own); the points
    in flight beside it and after it finish, with the results of a serial run."""
    raw = {
        "name": "dying-worker",
        "base": str(_write(tmp_path / "fig21.yaml", FIG21)),
        "parameters": {"controller.ion_current": [1.0, 1.5, 2.0, 2.5, 3.0]},
    }
    sweep = sweep_from_dict(raw, tmp_path)
    killer = next(i.digest for i in sweep_items(sweep) if i.columns["controller.ion_current"] == 2.0)
    res = run_sweep(sweep, tmp_path / "pool", workers=2, progress=False, executor=functools.partial(_die_for, killer))
    t = res.table
    assert list(t["status"]) == ["ok", "ok", "failed", "ok", "ok"]
    assert t.loc[2, "error"] == WORKER_DIED
    ref = run_sweep(sweep, tmp_path / "serial", serial=True, progress=False).table
    for col in ("load_power_kW", "scenario_digest"):
        assert [t.loc[i, col] for i in (0, 1, 3, 4)] == [ref.loc[i, col] for i in (0, 1, 3, 4)]


def test_a_point_that_cannot_reach_a_worker_is_failed_with_the_reason(tmp_path):
    """An executor the worker processes cannot receive (a local function: not picklable) fails
    each point with the reason instead of the whole sweep."""
    raw = {"name": "local-executor", "base": str(_write(tmp_path / "fig21.yaml", FIG21)),
           "parameters": {"controller.ion_current": [1.0, 2.0]}}  # fmt: skip

    def local(kind, scenario, run_dir=None):
        return execute(kind, scenario, run_dir)

    t = run_sweep(sweep_from_dict(raw, tmp_path), tmp_path / "out", workers=2, progress=False, executor=local).table
    assert list(t["status"]) == ["failed", "failed"]
    assert all("pickle" in e for e in t["error"])


def test_sweep_file_problems_are_reported_at_once(tmp_path):
    _write(tmp_path / "base.yaml", SHORT_BASE)
    raw = {
        "base": "base.yaml",
        "paramters": {},
        "parameters": {"tether.length_km": 15, "bad.key.path": [1]},
        "figures": [{"name": "f", "x": "a", "y": 3, "colour": "red"}],
    }
    with pytest.raises(SweepError) as info:
        sweep_from_dict(raw, tmp_path)
    text = str(info.value)
    for part in ("did you mean 'parameters'", "parameters.tether.length_km", "bad.key.path", "figures[0].y", "colour"):
        assert part in text
    with pytest.raises(SweepError, match="set.tether.lenght_km.*did you mean 'length_km'"):  # checked before any point
        sweep_from_dict({"base": "base.yaml", "set": {"tether.lenght_km": 3}}, tmp_path)
    with pytest.raises(ScenarioError, match="dt_s"):  # the base with the common set must be valid
        sweep_from_dict({"base": "base.yaml", "set": {"dt_s": 0}}, tmp_path)


def test_sweep_axes_columns_and_size_are_checked_before_any_point(tmp_path):
    _write(tmp_path / "base.yaml", SHORT_BASE)
    raw = {
        "base": "base.yaml",
        "parameters": {"teher.length_km": [1, 2], "orbit.substep": [1], "z": [{"label.a": 1, "durations": 5}]},
    }
    text = str(pytest.raises(SweepError, sweep_from_dict, raw, tmp_path).value)
    for part in ("unknown section 'teher'; did you mean 'tether'", "did you mean 'substeps'", "parameters.z[0]"):
        assert part in text
    figures = [{"name": "f", "x": "tether.length_km", "y": ["power.mean_loadW", "mass.total_kg"], "series": "nope"}]
    raw = {"base": "base.yaml", "parameters": {"tether.length_km": [5]}, "figures": figures, "columns": ["strategi"]}
    text = str(pytest.raises(SweepError, sweep_from_dict, raw, tmp_path).value)
    assert "figures[0].y = 'power.mean_loadW'" in text and "did you mean 'power.mean_load_W'" in text
    assert "figures[0].series" in text and "columns[0]" in text and "did you mean 'strategy'" in text
    assert "mass.total_kg" not in text.replace("figures[0].y = 'power", "")
    axes = {f"label.a{i}": list(range(10)) for i in range(5)}
    raw = {"base": "base.yaml", "parameters": axes, "points": [{"label.b": 1}, {"label.b": 2}]}
    assert point_count(raw) == 200_000
    with pytest.raises(SweepError, match=r"200000 points \(10 × 10 × 10 × 10 × 10 × 2\), more than the limit of 10000"):
        sweep_from_dict(raw, tmp_path)
    with pytest.raises(SweepError, match="more than the limit of 100"):
        sweep_from_dict({"base": "base.yaml", "parameters": {"label.a": list(range(101))}}, tmp_path, max_points=100)
    wide = {"base": "base.yaml", "parameters": {"label.a": list(range(101))}}
    assert len(sweep_from_dict(wide, tmp_path).points) == 101


def test_zipped_axes_labels_and_dates():
    sw = load_sweep(SWEEPS / "fig27-month-sunspot.yaml")
    assert len(sw.points) == 36 and sw.keys == ["label.month", "start", "environment.sunspot_number"]
    items = sweep_items(sw)
    assert items[0].columns["start"] == "1980-01-15T00:00:00Z" and items[-1].columns["label.month"] == 12
    assert items[-1].scenario.start == "1980-12-15T00:00:00Z"
    assert items[-1].scenario.params_of("environment")["sunspot_number"] == 120.0
    for name in ("fig41-hollow-bare", "fig42-hollow-contactor"):
        for item in sweep_items(load_sweep(SWEEPS / f"{name}.yaml")):
            t = item.scenario.params_of("tether")
            area = math.pi / 4 * (t["diameter"] ** 2 - t["hollow_inner_diameter"] ** 2)
            assert area == pytest.approx(math.pi * 1e-6, rel=1e-5)  # the 2 mm solid wire's section


def test_every_shipped_sweep_loads_and_every_point_is_valid():
    files = sweep_files()
    assert files and files[0].parent == library_dir() / "sweeps"
    names = set()
    for path in files:
        sw = load_sweep(path)
        assert path.read_text().startswith("# Thesis Fig"), path
        assert sw.figures, path
        names.add(sw.name)
        bad = [(i.columns, i.error) for i in sweep_items(sw) if i.error]
        assert not bad, (path, bad)
    for fig in ("21", "22", "23", "24", "25", "26", "27", "34", "35", "36", "37", "39", "40", "41", "42", "43", "44"):
        assert any(n.startswith(f"fig{fig}-") for n in names), fig


def test_cli_sweep_list_and_serial(tmp_path, capsys):
    assert cli_main(["sweep", str(SWEEPS / "fig39-bare-thruster-fixed.yaml"), "--list"]) == 0
    assert "12 points" in capsys.readouterr().out
    out = tmp_path / "o"
    args = ["sweep", str(SWEEPS / "fig39-bare-thruster-fixed.yaml"), "--serial", "--out", str(out), "--quiet"]
    assert cli_main(args) == 0
    t = pd.read_csv(out / "results.csv")
    full = t[t["tether.bare_length_km"] == 20].iloc[0]  # fully bare: model-notes §5.4, 95.4 A, η = 0.19
    assert full["operating_point.current"] == pytest.approx(95.4, abs=0.5)
    assert full["operating_point.efficiency"] == pytest.approx(0.19, abs=0.01)
    assert (t["operating_point.current"].diff().dropna() > 0).all()  # more bare length collects more
    assert "12 from the cache" in (cli_main(args) == 0 and capsys.readouterr().err)


def test_fixed_condition_design_point_finds_the_matching_ionization_fraction():
    """model-notes §3: the f at I_ia0 = 1 A that matches the power of I_ia0 = 2 A, f = 1 is f* = 0.24."""
    p2 = evaluate(fixed_condition_from_dict(FIG21, ["controller.ion_current=2"]))["load_power_kW"]
    raw = dict(FIG21, target={"field": "load_power_kW", "value": p2, "parameter": "tether.ionization_fraction"})
    raw["target"]["bracket"] = [0.1, 0.9]
    result = execute("fixed_condition", fixed_condition_from_dict(raw))
    assert result["status"] == OK, result["error"]
    dp = result["summary"]["design_point"]
    assert dp["converged"] and dp["value"] == pytest.approx(0.24, abs=0.005)
    assert result["summary"]["load_power_kW"] == pytest.approx(p2, abs=dp["tolerance"])
