"""A generated corpus of malformed inputs, each run through the command line in-process (issue 15).

Every case is one ``edtsim.cli.main([...])`` call with its input files written to a fresh
folder: a scenario file (encodings, YAML limits, dates, numbers, keys, cross-field rules), a
``--set`` value, a command-line flag of run / validate / sweep / replay / export-ssp, or a sweep
file.  Each must give a non-zero exit status, no traceback, a message that names the field or
the problem, and leave no output folder behind (``--out`` points into the case's folder; every
refusal here happens before a run starts).

Extension point for damaged recordings (another part of issue 15): add generators to
:data:`RECORDING_CASES`; each takes the path of a small valid ``run.mcap`` (fixture
``recording``) and returns :class:`Case` objects whose ``argv`` may use ``{mcap}``.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from edtsim import cli

BASE = "name: m\nduration_s: 60\nrecord: false\n"  # a valid start for the files below


@dataclass
class Case:
    id: str
    argv: list[str]  #: ``{dir}`` = the case's folder, ``{mcap}`` = a small valid recording
    files: dict[str, bytes] = field(default_factory=dict)
    expect: tuple[str, ...] = ()  #: every one must appear in stderr (case-insensitive)


def _scenario(cid: str, content: bytes | str, *expect: str, command: str = "validate", **kw) -> Case:
    data = content.encode() if isinstance(content, str) else content
    argv = [command, "{dir}/s.yaml"]
    if command == "run":
        argv += ["--out", "{dir}/out", "--quiet", "--no-record"]
    if command == "export-ssp":
        argv += ["--out", "{dir}/out/system.ssp"]
    return Case(f"scenario-{command}-{cid}", argv, {"s.yaml": data}, expect, **kw)


# --- scenario files: bytes, YAML, limits -------------------------------------------------------


def _file_cases() -> list[Case]:
    text = BASE + "description: Fläche\n"
    enc = {
        "utf16le-bom": (b"\xff\xfe" + text.encode("utf-16-le"), "UTF-16"),
        "utf16be-bom": (b"\xfe\xff" + text.encode("utf-16-be"), "UTF-16"),
        "utf32-bom": (b"\xff\xfe\x00\x00" + text.encode("utf-32-le"), "UTF-32"),
        "latin1": (text.encode("latin-1"), "byte offset"),
        "cp1252": ((BASE + "description: “quoted”\n").encode("cp1252"), "byte offset"),
        "binary": (bytes(range(256)) * 4, "byte offset"),
        "gzip-magic": (b"\x1f\x8b\x08\x00" + bytes(64), "byte offset"),
        "nul-byte": (BASE.encode() + b"x: \x00\n", "yaml"),
        "truncated-utf8": (BASE.encode() + b"description: caf\xc3\n", "byte offset"),
    }
    syntax = {
        "empty": ("", "empty"),
        "blank": ("\n\n   \n", "empty"),
        "comments-only": ("# nothing\n# here\n", "empty"),
        "unclosed-list": (BASE + "orbit: [1, 2\n", "yaml"),
        "unclosed-map": (BASE + "orbit: {a: 1\n", "yaml"),
        "tab-indent": (BASE + "orbit:\n\tinitial_altitude_km: 300\n", "yaml"),
        "bad-indent": (BASE + "orbit:\n  a: 1\n b: 2\n", "yaml"),
        "duplicate-key": (BASE + "dt_s: 5\ndt_s: 6\n", "duplicate key"),
        "duplicate-param": (BASE + "tether:\n  length_km: 5\n  length_km: 6\n", "duplicate key"),
        "two-documents": (BASE + "---\nname: other\n", "yaml"),
        "python-tag": (BASE + "description: !!python/object/apply:os.system [ls]\n", "constructor"),
        "unknown-alias": (BASE + "description: *nothing\n", "yaml"),
        "list-key": (BASE + "? [a, b]\n: 1\n", "mapping key"),
        "map-key-in-section": (BASE + "tether: {? {a: 1} : 2}\n", "mapping key"),
        "top-list": ("- a\n- b\n", "must be a mapping"),
        "top-scalar": ("just text\n", "must be a mapping"),
        "top-number": ("42\n", "must be a mapping"),
        "section-list": (BASE + "tether: [1, 2]\n", "tether", "mapping"),
        "section-scalar": (BASE + "orbit: 300\n", "orbit", "mapping"),
        "deep-lists": (BASE + "description: " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper"),
        "deep-maps": (BASE + "description: " + "{a: " * 200 + "1" + "}" * 200 + "\n", "nested deeper"),
        "deep-block": (BASE + "".join(f"{'  ' * i}k{i}:\n" for i in range(60)) + "  " * 60 + "x: 1\n", "nested deeper"),
        "many-aliases": (BASE + "a: &a 1\nb: [" + ", ".join(["*a"] * 500) + "]\n", "aliases"),
        "alias-bomb": (
            BASE
            + "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
            + "".join(f"{c}: &{c} [{', '.join([f'*{p}'] * 10)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
            + "description: *i\n",
            "aliases are expanded",
        ),
        "huge-file": (BASE + "description: " + "x" * (1 << 20) + "\n", "larger than"),
        "long-integer": (BASE + "dt_s: " + "9" * 5000 + "\n", "dt_s"),
    }
    cases = [_scenario(k, v, e) for k, (v, e) in enc.items()]
    cases += [_scenario(k, v[0], *v[1:]) for k, v in syntax.items()]
    # the same refusals through run (no folder left) and export-ssp (the SSP input file)
    for k in ("utf16le-bom", "latin1", "empty", "alias-bomb", "deep-lists", "list-key"):
        content, expect = (enc.get(k) or syntax[k])[0], (enc.get(k) or syntax[k])[1:]
        cases.append(_scenario(k, content, *expect, command="run"))
        cases.append(_scenario(k, content, *expect, command="export-ssp"))
    return cases


# --- scenario fields: dates, numbers, keys, cross-field rules ----------------------------------

_DATES = [
    "1980-02-30T00:00:00Z", "1980-04-15T25:00:00Z", "1980-04-15T10:61:00Z", "1980-13-01T00:00:00Z",
    "1980-00-10", "1899-12-31T23:59:59Z", "2030-01-02T00:00:00Z", "1980-04-15T00:00:00+25:00",
    "yesterday", "12:30", "1980-04-15 00:00:00 UTC", "[1980, 4, 15]",
]  # fmt: skip

_BAD_NUMBERS = {
    "huge-int": "1" + "0" * 400, "huge-neg-int": "-1" + "0" * 400, "overflow-float": "1e400",
    "neg-overflow": "-1e400", "nan": ".nan", "inf": ".inf", "neg-inf": "-.inf", "text": "abc",
    "list": "[1, 2]", "map": "{a: 1}", "bool": "true", "null": "null", "digits-5000": "7" * 5000,
}  # fmt: skip

#: (field as written, section or None) of numeric fields, integers included
_NUMERIC_FIELDS = [
    ("dt_s", None), ("duration_days", None), ("duration_s", None), ("duration_h", None),
    ("substeps", "orbit"), ("zonal_degree", "orbit"), ("initial_altitude_km", "orbit"),
    ("initial_inclination_deg", "orbit"), ("vehicle_mass_kg", "orbit"), ("n_tethers", "tether"),
    ("length_km", "tether"), ("diameter_mm", "tether"), ("igrf_degree", "environment"),
    ("sunspot_number", "environment"), ("ion_current", "controller"), ("regulator_efficiency", "power"),
]  # fmt: skip


def _yaml_field(name: str, section: str | None, value: str) -> str:
    base = "name: m\nrecord: false\n" + ("" if name.startswith("duration") else "duration_s: 60\n")
    return base + (f"{section}:\n  {name}: {value}\n" if section else f"{name}: {value}\n")


def _field_cases() -> list[Case]:
    cases = [_scenario(f"start-{i}", BASE + f"start: {d}\n", "start") for i, d in enumerate(_DATES)]
    for fname, section in _NUMERIC_FIELDS:
        shown = f"{section}.{fname}" if section else fname
        for vid, value in _BAD_NUMBERS.items():
            if vid == "null" and section is None:
                continue  # an explicit null top-level field means its default
            cases.append(_scenario(f"{shown}-{vid}", _yaml_field(fname, section, value), shown))
    cases += [_scenario(f"int-fraction-{f}", _yaml_field(f, s, "1.5"), f"{s}.{f}") for f, s in
              (("substeps", "orbit"), ("n_tethers", "tether"), ("igrf_degree", "environment"))]  # fmt: skip
    unknown = {
        "top-typo": (BASE + "duraton_days: 1\n", "duraton_days", "did you mean"),
        "section-typo": (BASE + "teher: {length_km: 5}\n", "teher", "did you mean"),
        "param-typo": (BASE + "tether: {lenght_km: 5}\n", "tether.lenght_km", "did you mean"),
        "bad-suffix": (BASE + "tether: {length_deg: 5}\n", "tether.length_deg", "suffix"),
        "two-spellings": (BASE + "tether: {length_km: 5, length: 5000}\n", "already given"),
        "two-durations": ("name: m\nduration_s: 60\nduration_h: 1\n", "give only one"),
        "epoch-by-hand": (BASE + "orbit: {epoch_unix: 0}\n", "orbit.epoch_unix", "start"),
        "bad-choice": (BASE + "tether: {anode_model: magic}\n", "tether.anode_model", "one of"),
        "bad-master": (BASE + "master: newton\n", "master", "one of"),
        "bad-record": (BASE.replace("record: false", "record: maybe"), "record", "true or false"),
        "bad-name": (BASE.replace("name: m", "name: 'a b/c'"), "name"),
        "dt-over-duration": ("name: m\nduration_s: 10\ndt_s: 20\n", "dt_s", "exceed"),
        "dt-fraction-ns": (BASE + "dt_s: 1.0000000001\n", "dt_s", "nanoseconds"),
        "target-two-forms": (BASE + "target: {mean_thrust_N: 4, hold_semimajor_axis: true}\n", "target", "exactly one"),
        "analysis-unknown": (BASE + "analysis: {specific_powr: 3}\n", "analysis.specific_powr"),
    }
    cases += [_scenario(k, v[0], *v[1:]) for k, v in unknown.items()]
    cross = {
        "bare-thruster-contactor": ("controller: {strategy: bare_thruster}\n", "controller.strategy", "anode_model"),
        "thrust-mode-bare-contactor": (
            "controller: {strategy: thruster_thrust, setpoint: 2}\ntether: {anode_model: bare_contactor}\n",
            "controller.strategy",
            "bare_contactor",
        ),
        "current-mode-bare": (
            "controller: {strategy: thruster_current, setpoint: 2}\ntether: {anode_model: bare}\n",
            "controller.strategy",
        ),
        "mixed-bare": (
            "controller: {strategy: mixed, mixed_thrust_power: 1000}\ntether: {anode_model: bare}\n",
            "mixed",
        ),
        "no-ion-current": ("controller: {ion_current: 0, ion_current_cap: 0}\n", "controller.ion_current"),
        "no-plasma": (
            "environment: {ionosphere_model: constant, n_e_constant: 0}\n",
            "environment.n_e_constant",
        ),
        "above-pyiri": ("orbit: {initial_altitude_km: 2500}\n", "orbit.initial_altitude_km", "pyiri"),
        "above-msis": (
            "environment: {atmosphere_model: msis, ionosphere_model: constant}\norbit: {initial_altitude_km: 1200}\n",
            "orbit.initial_altitude_km",
            "msis",
        ),
        "apogee-above-pyiri": ("orbit: {initial_eccentricity: 0.4}\n", "orbit.initial_eccentricity", "apogee"),
        "perigee-below-floor": (
            "orbit: {initial_altitude_km: 400, initial_eccentricity: 0.045, initial_true_anomaly_deg: 180}\n",
            "perigee",
        ),
        "igrf-end": ("start: 2029-12-31T23:59:30Z\n", "IGRF"),
        "f107-near-zero": ("environment: {atmosphere_model: msis, f107_override: 10}\n", "environment.f107_override"),
        "drag-rk4": ("orbit: {vehicle_mass_kg: 1, substeps: 1}\nduration_days: 1\n", "orbit.substeps", "substeps ≥"),
        "thrust-overheats": (
            "controller: {strategy: thruster_thrust, setpoint: 100000}\n",
            "controller.setpoint",
            "operating range",
        ),
        "current-overheats": ("controller: {strategy: thruster_current, setpoint: 5000}\n", "controller.setpoint"),
    }
    base = "name: m\nrecord: false\n"
    for k, (body, *expect) in cross.items():
        body = body if "duration" in body else "duration_s: 60\n" + body
        for command in ("validate", "run"):
            cases.append(_scenario(f"cross-{k}", base + body, *expect, command=command))
    return cases


# --- --set values -------------------------------------------------------------------------------


def _set_cases() -> list[Case]:
    sets = {
        "no-equals": ("tether.length", "key=value"),
        "empty-key": ("=5", "key=value"),
        "three-parts": ("a.b.c=1", "component.parameter"),
        "empty-part": ("tether.=1", "component.parameter"),
        "duration-zero": ("duration_days=0", "duration_days"),
        "duration-negative": ("duration_days=-5", "duration_days"),
        "duration-nan": ("duration_days=.nan", "duration_days"),
        "duration-text": ("duration_days=abc", "duration_days"),
        "duration-huge": ("duration_days=1e400", "duration_days"),
        "dt-zero": ("dt_s=0", "dt_s"),
        "dt-inf": ("dt_s=.inf", "dt_s"),
        "unknown-top": ("dt=5", "dt", "did you mean"),
        "unknown-section": ("teher.length_km=5", "teher"),
        "unknown-param": ("tether.lenght_km=5", "tether.lenght_km"),
        "section-not-map": ("tether=5", "tether"),
        "bad-start": ("start=1980-02-30", "start"),
        "bad-hour": ("start=1980-04-15T25:00:00Z", "start"),
        "substeps-inf": ("orbit.substeps=.inf", "orbit.substeps"),
        "substeps-nan": ("orbit.substeps=.nan", "orbit.substeps"),
        "n-tethers-huge": ("tether.n_tethers=" + "9" * 500, "tether.n_tethers"),
        "zonal-inf": ("orbit.zonal_degree=.inf", "orbit.zonal_degree"),
        "zonal-3.5": ("orbit.zonal_degree=3.5", "orbit.zonal_degree"),
        "unclosed": ("tether.length_km=[1", "tether.length_km"),
        "alias": ("tether.length_km=*a", "tether.length_km"),
        "anchor-list": ("tether.length_km=&a [*a]", "tether.length_km"),
        "strategy-anode": ("controller.strategy=bare_thruster", "controller.strategy"),
        "record-text": ("record=perhaps", "record"),
        "master": ("master=newton", "master"),
        "altitude-high": ("orbit.initial_altitude_km=5000", "orbit.initial_altitude_km"),
        "python-tag": ("name=!!python/name:os.system", "name"),
    }
    cases = []
    for k, (text, *expect) in sets.items():
        cases.append(Case(f"set-validate-{k}", ["validate", "baseline", "--set", text], {}, tuple(expect)))
        cases.append(
            Case(f"set-run-{k}", ["run", "short", "--set", text, "--out", "{dir}/out", "--quiet"], {}, tuple(expect))
        )
    # a bad value in the file is reported even when the command line replaces it
    for value in ("abc", ".nan", "-5", "0"):
        body = f"name: m\nrecord: false\nduration_days: {value}\n"
        files, expect = {"s.yaml": body.encode()}, ("duration_days", "file")
        run = ["run", "{dir}/s.yaml", "--days", "0.001", "--out", "{dir}/out", "--quiet"]
        cases.append(Case(f"shadowed-days-{value}", run, files, expect))
        cases.append(
            Case(f"shadowed-set-{value}", ["validate", "{dir}/s.yaml", "--set", "duration_s=60"], files, expect)
        )
    files = {"s.yaml": (BASE + "tether: {length_km: abc}\n").encode()}
    argv = ["validate", "{dir}/s.yaml", "--set", "tether.length_km=15"]
    cases.append(Case("shadowed-param", argv, files, ("tether.length_km", "file")))
    return cases


# --- command-line flags -------------------------------------------------------------------------


def _flag_cases() -> list[Case]:
    out = ["--out", "{dir}/out", "--quiet"]
    flags = {
        "run-days-text": (["run", "short", "--days", "abc", *out], "--days"),
        "run-days-nan": (["run", "short", "--days", "nan", *out], "duration_days"),
        "run-days-inf": (["run", "short", "--days", "inf", *out], "duration_days"),
        "run-days-zero": (["run", "short", "--days", "0", *out], "duration_days"),
        "run-days-negative": (["run", "short", "--days=-1", *out], "duration_days"),
        "run-dt-text": (["run", "short", "--dt", "ten", *out], "--dt"),
        "run-dt-zero": (["run", "short", "--dt", "0", *out], "dt_s"),
        "run-dt-nan": (["run", "short", "--dt", "nan", *out], "dt_s"),
        "run-dt-huge": (["run", "short", "--dt", "1e300", *out], "dt_s"),
        "run-master": (["run", "short", "--master", "newton", *out], "--master"),
        "run-transport": (["run", "short", "--transport", "carrier-pigeon", *out], "--transport"),
        "run-unknown-flag": (["run", "short", "--dayz", "1", *out], "unrecognized"),
        "run-no-such-file": (["run", "{dir}/missing.yaml", *out], "no such file"),
        "run-not-library": (["run", "thesis/no-such-case", *out], "no library scenario"),
        "run-folder": (["run", "{dir}", *out], "not a file"),
        "run-long-name": (["run", "x" * 300, *out], "not a usable path"),
        "run-bag-no-record": (["run", "short", "--bag", "--no-record", *out], "--bag"),
        "run-replace-no-replay": (["run", "short", "--replace", "environment", *out], "--replay"),
        "validate-no-such": (["validate", "no-such-scenario"], "no library scenario"),
        "validate-typo": (["validate", "baselin"], "did you mean 'baseline'"),
        "validate-old-path": (["validate", "scenarios/nothing/baseline.yaml"], "no such file"),
        "sweep-no-file": (["sweep", "{dir}/none.yaml", "--out", "{dir}/out"], "cannot be read"),
        "sweep-workers-zero": (["sweep", "{dir}/none.yaml", "--workers", "0", "--out", "{dir}/out"], "workers"),
        "sweep-workers-text": (["sweep", "{dir}/none.yaml", "--workers", "two", "--out", "{dir}/out"], "--workers"),
        "sweep-max-points-zero": (
            ["sweep", "{dir}/none.yaml", "--max-points", "0", "--out", "{dir}/out"],
            "max-points",
        ),
        "sweep-max-points-text": (["sweep", "{dir}/none.yaml", "--max-points", "many"], "--max-points"),
        "replay-rate-text": (["replay", "{mcap}", "--rate", "fast-ish", "--quiet"], "--rate"),
        "replay-rate-negative": (["replay", "{mcap}", "--rate=-2", "--quiet"], "rate must be > 0"),
        "replay-start-text": (["replay", "{mcap}", "--start", "soon", "--quiet"], "--start"),
        "replay-no-file": (["replay", "{dir}/none.mcap", "--quiet"], "none.mcap"),
        "report-no-file": (["report", "{dir}/none.mcap", "--out", "{dir}/out"], "none.mcap"),
        "ssp-no-such": (["export-ssp", "no-such-scenario", "--out", "{dir}/out/x.ssp"], "no library scenario"),
        "ssp-bad-set": (["export-ssp", "short", "--set", "dt_s=0", "--out", "{dir}/out/x.ssp"], "dt_s"),
    }
    cases = [Case(f"flag-{k}", argv, {}, tuple(expect)) for k, (argv, *expect) in flags.items()]
    summaries = {  # the summary.json that `analyze power-systems --summary` reads
        "latin1": '{"power": {"delivered_W": 1, "note": "é"}}'.encode("latin-1"),
        "utf16": b"\xff\xfe" + '{"power": {}}'.encode("utf-16-le"),
        "not-json": b"power: 1\n",
        "deep": b"[" * 100000 + b"]" * 100000,
        "list": b"[1, 2]",
        "empty": b"",
    }
    for k, data in summaries.items():
        argv = ["analyze", "power-systems", "--summary", "{dir}/summary.json", "--out", "{dir}/out", "--no-plots"]
        cases.append(Case(f"flag-analyze-summary-{k}", argv, {"summary.json": data}, ("--summary",)))
    return cases


# --- sweep files --------------------------------------------------------------------------------

_SWEEP = "name: sw\nbase: short\nset: {duration_s: 60, record: false}\n"


def _sweep_cases() -> list[Case]:
    sweeps = {
        "empty": ("", "empty"),
        "utf16": (b"\xff\xfe" + _SWEEP.encode("utf-16-le"), "UTF-16"),
        "latin1": ((_SWEEP + "description: Größe\n").encode("latin-1"), "byte offset"),
        "alias-bomb": (
            _SWEEP
            + "x: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n"
            + "".join(
                f"x{i}: &{c} [{', '.join([f'*{p}'] * 10)}]\n" for i, (p, c) in enumerate(zip("abcdefgh", "bcdefghi"))
            )
            + "parameters: {tether.length_km: *i}\n",
            "aliases are expanded",
        ),
        "no-base": ("name: sw\nparameters: {tether.length_km: [1]}\n", "base", "required"),
        "bad-base": ("name: sw\nbase: nowhere\n", "base"),
        "long-base": ("name: sw\nbase: " + "b" * 300 + "\n", "base", "not a usable path"),
        "list-base": ("name: sw\nbase: [1, 2]\n", "base"),
        "unknown-field": (_SWEEP + "paramters: {tether.length_km: [1]}\n", "paramters", "did you mean"),
        "axis-not-list": (_SWEEP + "parameters: {tether.length_km: 5}\n", "parameters.tether.length_km"),
        "axis-empty": (_SWEEP + "parameters: {tether.length_km: []}\n", "parameters.tether.length_km"),
        "axis-mixed": (_SWEEP + "parameters: {z: [1, {tether.length_km: 2}]}\n", "mix"),
        "axis-unknown-param": (_SWEEP + "parameters: {tether.lenght_km: [1, 2]}\n", "tether.lenght_km", "length_km"),
        "axis-unknown-section": (_SWEEP + "parameters: {teher.length_km: [1, 2]}\n", "teher", "tether"),
        "axis-unknown-top": (_SWEEP + "parameters: {duraton_s: [60]}\n", "duraton_s", "duration_s"),
        "zipped-unknown": (_SWEEP + "parameters: {z: [{tether.lenght_km: 2, label.a: 1}]}\n", "tether.lenght_km"),
        "set-unknown": (_SWEEP.replace("record: false", "record: false, orbit.substep: 2"), "set.orbit.substep"),
        "set-not-map": ("name: sw\nbase: short\nset: [1]\n", "set"),
        "point-unknown": (_SWEEP + "points: [{controller.ion_curent: 1}]\n", "controller.ion_curent"),
        "points-not-list": (_SWEEP + "points: {a: 1}\n", "points"),
        "key-three-parts": (_SWEEP + "parameters: {a.b.c: [1]}\n", "a.b.c"),
        "too-many-points": (
            _SWEEP + "parameters:\n" + "".join(f"  label.a{i}: [{', '.join(map(str, range(10)))}]\n" for i in range(6)),
            "1000000 points",
            "max-points",
        ),
        "figure-x": (
            _SWEEP
            + "parameters: {tether.length_km: [5]}\nfigures: [{name: f, x: tether.lenght_km, y: power.mean_load_W}]\n",
            "figures[0].x",
            "did you mean",
        ),  # fmt: skip
        "figure-y": (
            _SWEEP
            + "parameters: {tether.length_km: [5]}\nfigures: [{name: f, x: tether.length_km, y: power.mean_loadW}]\n",
            "figures[0].y",
            "power.mean_load_w",
        ),  # fmt: skip
        "figure-series": (_SWEEP + "figures: [{name: f, x: point, y: status, series: nope}]\n", "figures[0].series"),
        "figure-dup": (
            _SWEEP + "figures: [{name: f, x: point, y: status}, {name: f, x: point, y: status}]\n",
            "unique",
        ),
        "figure-kind": (_SWEEP + "figures: [{name: f, x: point, y: status, kind: pie}]\n", "kind"),
        "columns-unknown": (_SWEEP + "columns: [mass.totl_kg]\n", "columns[0]", "mass.total_kg"),
        "base-invalid-set": ("name: sw\nbase: short\nset: {dt_s: 0}\n", "dt_s"),
    }
    cases = []
    for k, (content, *expect) in sweeps.items():
        data = content.encode() if isinstance(content, str) else content
        for extra in ([], ["--list"]):
            cases.append(
                Case(
                    f"sweep-{k}{'-list' if extra else ''}",
                    ["sweep", "{dir}/sw.yaml", "--out", "{dir}/out", "--serial", "--quiet", *extra],
                    {"sw.yaml": data},
                    tuple(expect),
                )
            )
    return cases


#: extension point: generators of damaged-recording cases (argument: a small valid run.mcap)
RECORDING_CASES: list[Callable[[Path], list[Case]]] = []

CASES = [*_file_cases(), *_field_cases(), *_set_cases(), *_flag_cases(), *_sweep_cases()]


def test_the_corpus_is_large_and_its_ids_unique():
    ids = [c.id for c in CASES]
    assert len(set(ids)) == len(ids), [i for i in ids if ids.count(i) > 1]
    assert len(CASES) >= 300, len(CASES)


@pytest.fixture(scope="session")
def recording(tmp_path_factory) -> Path:
    """A small valid recording (the input of the replay flag cases and of RECORDING_CASES)."""
    out = tmp_path_factory.mktemp("rec") / "run"
    assert cli.main(["run", "short", "--set", "duration_s=30", "--out", str(out), "--quiet"]) == 0
    return out / "run.mcap"


def _check(case: Case, tmp_path: Path, recording: Path, capsys) -> None:
    for name, data in case.files.items():
        (tmp_path / name).write_bytes(data)
    argv = [a.replace("{dir}", str(tmp_path)).replace("{mcap}", str(recording)) for a in case.argv]
    capsys.readouterr()
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse refuses a flag with exit status 2
        code = exc.code
    err = capsys.readouterr().err
    assert code not in (0, None), f"accepted: {argv}\n{err}"
    assert "Traceback" not in err, err
    low = err.lower()
    missing = [e for e in case.expect if e.lower() not in low]
    assert not missing, f"{missing} not in:\n{err}"
    assert re.search(r"error|invalid|refus|must|unrecognized", low), err
    assert not (tmp_path / "out").exists(), "a refused command left an output folder"


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_malformed_input_is_refused_cleanly(case: Case, tmp_path: Path, recording: Path, capsys):
    _check(case, tmp_path, recording, capsys)


def test_recording_cases(tmp_path: Path, recording: Path, capsys):
    """The damaged-recording cases (none until a generator is added to RECORDING_CASES)."""
    for make in RECORDING_CASES:
        for case in make(recording):
            folder = tmp_path / case.id
            folder.mkdir()
            _check(case, folder, recording, capsys)
