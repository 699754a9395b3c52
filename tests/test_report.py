"""``edtsim report`` (edtsim/report.py): PNG figures and the HTML page, from the MCAP file alone.

Checks: every PNG is a valid, non-empty image (Pillow), each figure has the expected axes
and number of plotted series (the manifest is counted from the Matplotlib figures; the
expected numbers are written here from the figure list of the module docstring), every
axis label carries a unit, and the HTML links every figure and shows the summary.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from PIL import Image

from edtsim.cli import main as cli_main
from edtsim.orchestrator import Orchestrator
from edtsim.recorder import McapRecorder
from edtsim.report import INDEX_FILE, MANIFEST_FILE, make_report
from edtsim.runner import run_scenario
from edtsim.scenario import find_scenario, load_scenario

UNIT = re.compile(r"\[[^\]]+\]")

#: generator run with a plasma contactor: figure → lines per axes
GENERATOR = {
    "voltage": [1],
    "power": [3],  # generated, delivered, battery-leveled line
    "current": [1],
    "efficiency": [1],
    "anode": [1],
    "collection": [1],  # cloud radius
    "thermal": [1, 1],  # temperature, resistance
    "orbit": [1, 1, 1, 1, 1],  # a, e, i, node, perigee
    "mass": [0],  # bars, no lines
}


@pytest.fixture(scope="module")
def generator_run(tmp_path_factory) -> Path:
    """A 20-minute baseline run; only its run.mcap is kept, in a directory of its own."""
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=1200"])
    out = tmp_path_factory.mktemp("gen")
    run_scenario(sc, out / "run")
    alone = out / "alone"
    alone.mkdir()
    shutil.copy(out / "run" / "run.mcap", alone / "run.mcap")
    shutil.rmtree(out / "run")  # the report must not need summary.json or scenario.yaml
    return alone / "run.mcap"


def check_png(path: Path) -> tuple[int, int]:
    assert path.is_file() and path.stat().st_size > 5000, path
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG"
        im.load()
        assert im.getextrema() != ((255, 255), (255, 255), (255, 255), (255, 255))  # not blank
        return im.size


def test_generator_report_figures_series_units_and_html(generator_run, tmp_path):
    report = make_report(generator_run, tmp_path / "rep")
    assert report.summary_source == "recording (summary record)"
    manifest = json.loads((tmp_path / "rep" / MANIFEST_FILE).read_text())
    got = {f["name"]: [a["lines"] for a in f["axes"]] for f in manifest["figures"]}
    assert got == GENERATOR
    assert manifest["skipped"] == {} and manifest["category"] == "generator"
    for f in manifest["figures"]:
        w, h = check_png(tmp_path / "rep" / f["file"])
        assert w == 800 and h >= 360  # 8 in wide at 100 dpi
        for ax in f["axes"]:
            assert UNIT.search(ax["ylabel"]), (f["name"], ax["ylabel"])
            assert UNIT.search(ax["xlabel"]) or ax["bars"], (f["name"], ax["xlabel"])  # bars: categories
    by_name = {f["name"]: f for f in manifest["figures"]}
    assert by_name["power"]["axes"][0]["labels"][2].startswith("battery-leveled P_D")
    assert [a["ylabel"] for a in by_name["orbit"]["axes"]] == [
        "semimajor axis [km]",
        "eccentricity [–]",
        "inclination [deg]",
        "node Ω [deg]",
        "perigee ω [deg]",
    ]
    assert by_name["mass"]["axes"][0]["bars"] == 6  # tether, regulator, battery, anode, cathode, misc.
    assert by_name["voltage"]["axes"][0]["xlabel"] == "time since start [min]"

    page = (tmp_path / "rep" / INDEX_FILE).read_text()
    for f in manifest["figures"]:
        assert f'<img src="{f["file"]}"' in page
    assert "Key figures" in page and "baseline" in page
    p_mean = report.summary["power"]["mean_load_W"]
    assert f"{p_mean * 1e-3:.6g}" in page  # the mean load power, in kW, in the table
    assert f"{report.summary['mass']['total_kg']:.6g}" in page
    assert "interrupted" not in page.lower().split("<h2>summary</h2>")[0]


def test_cli_report_defaults_to_a_report_folder_beside_the_recording(generator_run, capsys):
    assert cli_main(["report", str(generator_run)]) == 0
    out = capsys.readouterr()
    assert out.out.strip() == str(generator_run.parent / "report" / INDEX_FILE)
    assert (generator_run.parent / "report" / "orbit.png").is_file()
    assert cli_main(["report", str(generator_run), "--dpi", "5"]) == 2


def test_thruster_report(tmp_path):
    sc = load_scenario(find_scenario("thruster_power"), overrides=["duration_s=600"])
    run_scenario(sc, tmp_path / "run")
    report = make_report(tmp_path / "run" / "run.mcap")
    got = {f.name: [a.lines for a in f.axes] for f in report.figures}
    assert "power" not in got  # nothing generated
    assert got["thruster"] == [1, 1]
    assert [a.ylabel for a in next(f for f in report.figures if f.name == "thruster").axes] == [
        "thrust [N]",
        "supply power [kW]",
    ]
    assert got["mass"] == [0] and report.figures[-1].axes[0].bars == 5  # no battery (FLAG E4)
    for f in report.figures:
        check_png(report.out_dir / f.file)


def test_bare_tether_report_plots_the_collecting_length(tmp_path):
    sc = load_scenario(
        find_scenario("baseline"),
        overrides=["duration_s=300", "tether.anode_model=bare", "controller.strategy=max_power"],
    )
    run_scenario(sc, tmp_path / "run")
    report = make_report(tmp_path / "run" / "run.mcap")
    coll = next(f for f in report.figures if f.name == "collection")
    assert [a.ylabel for a in coll.axes] == ["bare collecting length [km]"]


def test_summary_is_recomputed_when_the_recording_has_none(tmp_path):
    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=300"])
    reference = run_scenario(sc, None, record=False).summary
    orch = Orchestrator.from_scenario(sc, observers=[McapRecorder(tmp_path / "bare.mcap")])  # no summary record
    orch.run()
    report = make_report(tmp_path / "bare.mcap", tmp_path / "rep")
    assert report.summary_source.startswith("recomputed")
    for path in (("power", "mean_load_W"), ("power", "delivered_W"), ("mass", "total_kg"), ("current", "max_abs_A")):
        assert report.summary[path[0]][path[1]] == pytest.approx(reference[path[0]][path[1]], rel=1e-12), path


def test_interrupted_run_is_reported_as_such(tmp_path):
    class StopAt:
        name = "stop"

        def on_start(self, meta):
            pass

        def on_step(self, k, t_ns, values):
            if k == 12:
                raise KeyboardInterrupt

        def on_end(self, status):
            pass

    sc = load_scenario(find_scenario("baseline"), overrides=["duration_s=600"])
    result = run_scenario(sc, tmp_path / "run", observers=[StopAt()])
    assert result.interrupted
    report = make_report(tmp_path / "run" / "run.mcap")
    page = report.html.read_text()
    at = result.summary["run"]["interrupted_at_s"]
    assert at == 110.0
    assert f"interrupted (Ctrl-C) at simulated time t = {at:g} s" in page


# --- every figure: a title, units and readable ticks (issue 11, item 4) -----------------------------

#: a tick label of at most 6 significant digits (e.g. "20.005", "−0.001", "6674", "1e-05")
READABLE_TICK = re.compile(r"^[−-]?(\d[\d,]*)?(\.\d+)?(e[−+-]?\d+)?$|^$")


def significant_digits(label: str) -> int:
    mantissa = re.split(r"e", label.replace("−", "-"))[0]
    return len(mantissa.replace("-", "").replace(".", "").replace(",", "").lstrip("0"))


def check_axes_labels(where: str, title: str, axes: list, *, categorical_x: bool = False) -> None:
    """Title; x and y labels with a unit in brackets; tick labels short, numeric, no offset text."""
    assert title.strip(), where
    for ax in axes:
        ylabel, xlabel = ax["ylabel"], ax["xlabel"]
        assert UNIT.search(ylabel), (where, ylabel)
        assert xlabel.strip() and (UNIT.search(xlabel) or categorical_x or ax.get("bars")), (where, xlabel)
        assert ax["offsets"] == ["", ""], (where, ax["offsets"])  # no "+2e4" / "1e-12" above the axis
        ticks = ax["yticks"] + ([] if categorical_x or ax.get("bars") else ax["xticks"])
        for t in ticks:
            assert READABLE_TICK.match(t), (where, ylabel, t)
            assert significant_digits(t) <= 6, (where, ylabel, ticks)
        assert len(ax["yticks"]) >= 2, (where, ylabel, ax["yticks"])


@pytest.mark.parametrize(
    ("scenario", "overrides", "category"),
    [
        ("baseline", ["duration_s=1200"], "generator"),
        ("thesis/thruster-power-20kW.yaml", ["duration_s=9000"], "thruster"),  # constant supply power
        ("thesis/mixed-20kW.yaml", ["duration_s=6000"], "mixed"),
    ],
)
def test_every_report_figure_has_a_title_units_and_readable_ticks(tmp_path, scenario, overrides, category):
    sc = load_scenario(find_scenario(scenario), overrides=overrides)
    run_scenario(sc, tmp_path / "run")
    make_report(tmp_path / "run" / "run.mcap", tmp_path / "rep")
    manifest = json.loads((tmp_path / "rep" / MANIFEST_FILE).read_text())
    assert manifest["category"] == category
    for f in manifest["figures"]:
        check_axes_labels(f"{scenario}/{f['file']}", f["title"], f["axes"])
    if category == "thruster":  # the held 20 kW: a flat line in a ±0.05 % band, plain ticks
        (supply,) = [a for f in manifest["figures"] if f["name"] == "thruster" for a in f["axes"][1:]]
        assert "20.000" in supply["yticks"], supply["yticks"]


def test_every_sweep_figure_has_a_title_units_and_readable_ticks(tmp_path):
    from edtsim.sweep.tables import FIGURES_MANIFEST

    out = tmp_path / "sweep"
    sweep = Path(__file__).resolve().parent.parent / "scenarios" / "thesis" / "sweeps" / "fig34-thruster-current.yaml"
    code = cli_main(["sweep", str(sweep), "--serial", "--set", "duration_days=0.01", "--out", str(out), "--quiet"])
    assert code == 0
    manifest = json.loads((out / FIGURES_MANIFEST).read_text())
    assert manifest
    for file, fig in manifest.items():
        check_png(out / file)
        check_axes_labels(file, fig["title"], fig["axes"])
        assert not any(a["ylabel"] == "supply_power.mean_W" for a in fig["axes"])  # names, not raw columns
        assert "supply power: mean [W]" in [a["ylabel"] for a in fig["axes"]]


def test_column_labels_name_the_quantity_and_its_unit():
    from edtsim.axes import column_label

    assert column_label("power.mean_load_W") == "power: mean load [W]"
    assert column_label("specific_power_W_per_kg") == "specific power [W/kg]"
    assert column_label("semimajor_axis_rate_km_per_day") == "semimajor axis rate [km/day]"
    assert column_label("tether.diameter_mm") == "tether diameter [mm]"
    assert column_label("controller.ion_current") == "controller ion current [A]"  # declared unit
    assert column_label("operating_point.current") == "operating point: current [A]"  # a tether output
    assert column_label("thruster_efficiency") == "thruster efficiency [–]"
    assert column_label("label.month") == "month"


def test_an_old_format_recording_is_reported(tmp_path):
    """Recordings from before UTC log times (log time from 0) still report, in simulation time."""
    old = Path(__file__).resolve().parent / "data" / "recordings" / "baseline-old-format.mcap"
    report = make_report(old, tmp_path / "rep")
    manifest = json.loads((tmp_path / "rep" / MANIFEST_FILE).read_text())
    assert manifest["category"] == "generator" and manifest["damage"] is None
    voltage = next(f for f in report.figures if f.name == "voltage").axes[0]
    assert voltage.xlabel == "time since start [min]" and voltage.xticks[0] == "0.0"
