"""Scenario loading and validation (edtsim/scenario.py)."""

from __future__ import annotations

import calendar
import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from toys import toy_classes

from edtsim.scenario import (
    DEFAULT_START,
    ScenarioError,
    describe_page,
    find_scenario,
    load_scenario,
    parse_override,
    scenario_from_dict,
)

TOYS = toy_classes("acc", "alg")
REPO = Path(__file__).resolve().parent.parent


def load(raw, overrides=(), classes=TOYS):
    return scenario_from_dict(raw, overrides=overrides, classes=classes)


def problems_of(raw, overrides=(), classes=TOYS):
    with pytest.raises(ScenarioError) as info:
        load(raw, overrides, classes)
    return info.value


# --- the shipped baseline (real components) -----------------------------------------------


def test_baseline_is_the_thesis_case():
    sc = load_scenario(REPO / "scenarios" / "baseline.yaml")
    orbit, tether = sc.params_of("orbit"), sc.params_of("tether")
    assert sc.name == "baseline"
    assert sc.start == "1980-04-15T00:00:00Z"
    assert sc.epoch_unix == calendar.timegm((1980, 4, 15, 0, 0, 0))
    assert (sc.dt_s, sc.duration_s, sc.n_steps, sc.master, sc.record) == (10.0, 86400.0, 8640, "gauss-seidel", True)
    assert orbit["initial_altitude"] == 300e3
    assert orbit["initial_inclination"] == pytest.approx(math.radians(1.0), rel=1e-15)
    assert orbit["vehicle_mass"] == 1e5
    assert tether["length"] == 20e3 and tether["diameter"] == pytest.approx(2e-3, rel=1e-15)
    assert tether["anode_model"] == "contactor" and tether["gas_molecular_weight"] == 40.0
    assert sc.params_of("environment")["sunspot_number"] == 60.0
    assert sc.params_of("controller")["strategy"] == "max_power"
    assert sc.params_of("controller")["ion_current"] == 1.0
    # derived defaults: FLAG O2 drag area d·L = 40 m², latitude band = inclination, epoch everywhere
    assert orbit["drag_area"] == pytest.approx(40.0, rel=1e-12)
    assert sc.params_of("environment")["band_latitude"] == pytest.approx(math.radians(1.0), rel=1e-15)
    for comp in sc.components:
        params = sc.params_of(comp)
        if "epoch_unix" in params:
            assert params["epoch_unix"] == sc.epoch_unix


def test_find_scenario_by_name_and_default():
    assert find_scenario() == REPO / "scenarios" / "baseline.yaml"
    assert find_scenario("baseline") == REPO / "scenarios" / "baseline.yaml"
    with pytest.raises(ScenarioError, match="no library scenario of that name.*edtsim scenarios"):
        find_scenario("no-such-scenario")
    with pytest.raises(ScenarioError, match="did you mean 'baseline'"):
        find_scenario("baselin")


def test_library_names_and_paths_from_any_folder(tmp_path, monkeypatch, capsys):
    """Paths are relative to the current folder; library names work from anywhere (issue 15)."""
    monkeypatch.chdir(tmp_path)
    lib = REPO / "scenarios"
    assert find_scenario("thesis/contactor-1A-max") == lib / "thesis" / "contactor-1A-max.yaml"
    assert find_scenario("short") == lib / "examples" / "short.yaml"
    assert find_scenario("examples/short") == lib / "examples" / "short.yaml"
    # a path below another folder is not found by its file name any more
    with pytest.raises(ScenarioError, match="no such file.*did you mean 'baseline'"):
        find_scenario("scenarios/baseline.yaml")
    # a file wins over the library entry of the same name, with a note
    (tmp_path / "baseline").write_text("name: mine\n")
    notes: list[str] = []
    assert find_scenario("baseline", note=notes.append) == tmp_path.joinpath("baseline").relative_to(tmp_path)
    assert notes and "instead of the library scenario 'baseline'" in notes[0]
    (tmp_path / "thesis").mkdir()
    mine = tmp_path / "thesis" / "contactor-1A-max.yaml"
    mine.write_text("name: mine\n")
    assert find_scenario("thesis/contactor-1A-max.yaml", note=notes.append).resolve() == mine
    with pytest.raises(ScenarioError, match="not a usable path"):
        find_scenario("x" * 300)


# --- suffixes and conversions -------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "value", "si"),
    [
        ("length_km", 15, 15e3),
        ("length_m", 150, 150.0),
        ("length_cm", 25_000, 250.0),
        ("length_mm", 2.0e6, 2000.0),
        ("angle_deg", 90, math.pi / 2),
        ("angle_rad", 0.5, 0.5),
        ("length", "1.5e4", 1.5e4),  # YAML 1.1 reads 1.5e4 as text: accepted as a number
    ],
)
def test_unit_suffix_conversion(key, value, si):
    sc = load({"acc": {key: value}})
    base = key.rsplit("_", 1)[0] if key not in ("length",) else key
    assert sc.params_of("acc")[base] == pytest.approx(si, rel=1e-15)


def test_suffix_must_fit_the_declared_unit():
    err = problems_of({"acc": {"length_deg": 3}})
    (p,) = err.problems
    assert p.field == "acc.length_deg"
    assert "converts to rad" in p.allowed and "in m" in p.allowed and "_km" in p.allowed


def test_suffix_on_a_string_parameter_is_an_error():
    (p,) = problems_of({"alg": {"mode_km": "double"}}).problems
    assert p.field == "alg.mode_km"


def test_same_parameter_twice_is_an_error():
    (p,) = problems_of({"acc": {"length": 1000, "length_km": 2}}).problems
    assert p.field == "acc.length_km" and "already given as acc.length" in p.allowed


def test_every_problem_is_reported_at_once_with_path_value_and_range():
    raw = {
        "name": "bad name with spaces",
        "start": "1899-12-31T00:00:00Z",
        "duraton_days": 1,  # typo
        "dt_s": -1,
        "master": "gauss",
        "record": "yes",
        "acc": {"lenght_km": 3, "length_km": 1e6, "gain": "high", "epoch_unix": 0},
        "alg": {"mode": "triple", "factr": 2},
        "acq": {},
    }
    err = problems_of(raw)
    by_field = {p.field: p for p in err.problems}
    assert set(by_field) == {
        "name",
        "start",
        "duraton_days",
        "dt_s",
        "master",
        "record",
        "acc.lenght_km",
        "acc.length_km",
        "acc.gain",
        "acc.epoch_unix",
        "alg.mode",
        "alg.factr",
        "acq",
    }
    assert "did you mean 'duration_days'" in by_field["duraton_days"].allowed
    assert "did you mean 'length_km'" in by_field["acc.lenght_km"].allowed
    assert "did you mean 'factor'" in by_field["alg.factr"].allowed
    assert "did you mean 'acc'" in by_field["acq"].allowed
    # the range check of the component, reported on the key as written, with the SI value
    rng = by_field["acc.length_km"]
    assert "must be in [100.0, 100000.0] m" in rng.allowed
    assert "1000000.0" in str(rng.value) and "1000000000.0" in str(rng.value)
    assert "1900-01-01" in by_field["start"].allowed
    assert "['double', 'other']" in by_field["alg.mode"].allowed
    assert "start" in by_field["acc.epoch_unix"].allowed
    text = str(err)
    assert "13 problems" in text
    for field in by_field:
        assert field in text


def test_component_cross_field_problems_are_collected_with_the_others():
    # a component's own range failures and a top-level failure come back together
    err = problems_of({"dt_s": 0, "acc": {"gain": 11, "x0": -2e6}})
    assert {p.field for p in err.problems} == {"dt_s", "acc.gain", "acc.x0"}


def test_dt_must_be_a_whole_number_of_ns_and_not_exceed_the_duration():
    assert "whole number of nanoseconds" in problems_of({"dt_s": 0.0012345678905}).problems[0].allowed
    assert "exceed the duration" in problems_of({"dt_s": 100, "duration_s": 50}).problems[0].allowed
    assert load({"dt_s": 0.1, "duration_s": 1}).dt_ns == 100_000_000


def test_duration_and_step_count():
    assert load({"duration_days": 0.02, "dt_s": 10}).n_steps == 173  # 1728 s → ends at 1730 s
    assert load({"duration_h": 1, "dt_s": 10}).n_steps == 360
    assert load({}).duration_s == 86400.0
    (p,) = problems_of({"duration_s": 10, "duration_h": 1}).problems
    assert "only one of" in p.allowed


# --- start / epoch --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "epoch", "canonical"),
    [
        ("1980-04-15T00:00:00Z", 324604800.0, "1980-04-15T00:00:00Z"),
        ("1980-04-15T02:00:00+02:00", 324604800.0, "1980-04-15T00:00:00Z"),
        ("1969-12-31T23:59:59Z", -1.0, "1969-12-31T23:59:59Z"),
        ("1900-01-01T00:00:00Z", -2208988800.0, "1900-01-01T00:00:00Z"),
        ("2029-06-01T12:30:00.250000Z", 1875011400.25, "2029-06-01T12:30:00.250000Z"),
    ],
)
def test_start_to_epoch(start, epoch, canonical):
    sc = load({"start": start})
    assert sc.epoch_unix == epoch
    assert sc.start == canonical
    assert sc.params_of("acc")["epoch_unix"] == epoch


def test_start_parsed_by_yaml_as_datetime(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("start: 1980-04-15T00:00:00Z\nacc:\n  length_km: 3\n")
    sc = load_scenario(path, classes=TOYS)
    assert sc.epoch_unix == 324604800.0 and sc.name == "s"
    path.write_text("start: 1980-04-15\n")
    assert load_scenario(path, classes=TOYS).epoch_unix == 324604800.0


def test_default_start_is_the_baseline_epoch():
    assert load({}).start == DEFAULT_START


# --- overrides --------------------------------------------------------------------------------


def test_overrides_replace_every_spelling():
    raw = {"duration_s": 100, "acc": {"length": 1000.0, "gain": 2}}
    sc = load(raw, ["acc.length_km=15", "duration_h=2", "dt_s=5", "alg.mode=other", "acc.angle_deg=-45"])
    assert sc.params_of("acc")["length"] == 15e3
    assert sc.duration_s == 7200.0 and sc.dt_s == 5.0
    assert sc.params_of("alg")["mode"] == "other"
    assert sc.params_of("acc")["angle"] == pytest.approx(-math.pi / 4, rel=1e-15)
    assert sc.params_of("acc")["gain"] == 2  # untouched
    assert raw["acc"]["length"] == 1000.0  # the input is not modified


def test_parse_override():
    assert parse_override("tether.length_km=15") == (("tether", "length_km"), 15)
    assert parse_override("name=run 1") == (("name",), "run 1")
    assert parse_override("acc.x0=[1, 2]") == (("acc", "x0"), [1, 2])
    for bad in ("novalue", "=3", "a.b.c=1", "a..b=1"):
        with pytest.raises(ScenarioError):
            parse_override(bad)


def test_override_problems_are_reported():
    err = problems_of({}, ["acc.length_km=1e7", "junk"])
    assert {p.field for p in err.problems} == {"--set"}


# --- canonical form ---------------------------------------------------------------------------


def test_canonical_round_trip_and_digest():
    sc = load({"name": "x", "dt_s": 5, "acc": {"length_km": 15, "angle_deg": 10}, "alg": {"mode": "other"}})
    again = load(sc.canonical())
    assert again == sc and hash(again) == hash(sc) and again.digest() == sc.digest()
    # key order does not matter
    reordered = dict(reversed(list(sc.canonical().items())))
    assert load(reordered).digest() == sc.digest()
    assert load({"name": "x", "dt_s": 5}).digest() != sc.digest()
    assert "epoch_unix" not in sc.canonical()["acc"]  # set by start


def test_canonical_yaml_file_loads_back(tmp_path):
    sc = load_scenario(REPO / "scenarios" / "baseline.yaml", overrides=["tether.length_km=15"])
    path = tmp_path / "scenario.yaml"
    path.write_text(sc.to_yaml())
    again = load_scenario(path)
    assert again == sc and again.digest() == sc.digest()
    assert again.params_of("orbit")["drag_area"] == pytest.approx(0.002 * 15e3, rel=1e-12)  # derived, kept


@settings(max_examples=40, deadline=None)
@given(
    length=st.floats(100.0, 1e5),
    angle=st.floats(-math.pi, math.pi),
    dt=st.integers(1, 3600),
)
def test_canonical_round_trip_property(length, angle, dt):
    sc = load({"dt_s": dt, "acc": {"length": length, "angle": angle}})
    assert load(sc.canonical()) == sc


# --- derived defaults (real components) -----------------------------------------------------


def test_drag_area_follows_the_tether_unless_given():
    base = REPO / "scenarios" / "baseline.yaml"
    sc = load_scenario(base, overrides=["tether.length_km=10", "tether.diameter_mm=3"])
    assert sc.params_of("orbit")["drag_area"] == pytest.approx(30.0, rel=1e-12)
    sc = load_scenario(base, overrides=["tether.length_km=10", "orbit.drag_area=55"])
    assert sc.params_of("orbit")["drag_area"] == 55.0


def test_band_latitude_follows_the_inclination():
    base = REPO / "scenarios" / "baseline.yaml"
    sc = load_scenario(base, overrides=["orbit.initial_inclination_deg=28.5"])
    assert sc.params_of("environment")["band_latitude"] == pytest.approx(math.radians(28.5), rel=1e-14)
    sc = load_scenario(base, overrides=["orbit.initial_inclination_deg=98"])  # retrograde: |lat| ≤ 82°
    assert sc.params_of("environment")["band_latitude"] == pytest.approx(math.radians(82.0), rel=1e-14)


def test_real_component_problems_are_collected(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "name: bad\norbit:\n  initial_altitude_km: 10\ntether:\n  length_km: 0.01\n  anode_model: balloon\n"
        "environment:\n  sunspot: 60\n"
    )
    err = pytest.raises(ScenarioError, load_scenario, path).value
    fields = {p.field for p in err.problems}
    # as written, plus the components' cross-field checks that the bad values trigger
    assert {"orbit.initial_altitude_km", "tether.length_km", "tether.anode_model", "environment.sunspot"} <= fields
    assert fields - {"orbit.initial_altitude_km", "tether.length_km", "tether.anode_model", "environment.sunspot"} <= {
        "tether.bare_length",
        "orbit.initial_eccentricity",
    }
    assert "did you mean 'sunspot_number'" in str(err)
    assert str(path) in str(err)


def test_analysis_section_is_validated():
    base = REPO / "scenarios" / "baseline.yaml"
    sc = load_scenario(base, overrides=["analysis.isp=300", "analysis.battery_model=eta_b"])
    assert dict(sc.analysis) == {"isp": 300.0, "battery_model": "eta_b"}
    assert sc.analysis_params()["analysis"] == {"isp": 300.0, "battery_model": "eta_b"}
    assert load_scenario(base, overrides=[]).analysis == ()
    with pytest.raises(ScenarioError, match="did you mean 'isp'"):
        load_scenario(base, overrides=["analysis.ips=300"])


# --- files ----------------------------------------------------------------------------------


def test_yaml_errors_and_duplicate_keys(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("acc:\n  gain: 1\n  gain: 2\n")
    with pytest.raises(ScenarioError, match="line 3.*duplicate key 'gain'"):
        load_scenario(path, classes=TOYS)
    path.write_text("acc: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(path, classes=TOYS)
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_scenario(tmp_path / "missing.yaml", classes=TOYS)
    path.write_text("- a list\n")
    with pytest.raises(ScenarioError, match="must be a mapping"):
        load_scenario(path, classes=TOYS)


def test_example_scenarios_are_valid():
    examples = sorted((REPO / "scenarios" / "examples").glob("*.yaml"))
    assert examples, "scenarios/examples/ ships example scenarios"
    for path in examples:
        load_scenario(path)


def test_docs_scenarios_md_is_generated():
    doc = (REPO / "docs" / "scenarios.md").read_text()
    assert doc == describe_page(), "regenerate with: edtsim validate --describe > docs/scenarios.md"


def test_scenarios_command_lists_the_library(tmp_path, monkeypatch, capsys):
    from edtsim import cli

    monkeypatch.chdir(tmp_path)
    assert cli.main(["scenarios"]) == 0
    rows = dict(line.split(None, 1) for line in capsys.readouterr().out.splitlines())
    assert {"baseline", "examples/short", "thesis/contactor-1A-max"} <= set(rows)
    assert not any(name.startswith(("thesis/sweeps/", "thesis/fixed/")) for name in rows)
    assert rows["examples/short"].startswith("Baseline tether and orbit for 2.4 hours")
    assert cli.main(["scenarios", "thesis/bare-thruster-*"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names and all(n.startswith("thesis/bare-thruster-") for n in names)
    assert cli.main(["validate", "thesis/contactor-1A-max"]) == 0  # by name, from another folder
    assert "contactor-1A-max.yaml: valid" in capsys.readouterr().out
