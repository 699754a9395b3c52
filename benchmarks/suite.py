"""Benchmark suite of issue 12: every figure and target in one run, with a final table.

``make bench`` runs it.  In one invocation, on one machine and under the same load:

1. **The day** — ``edtsim run scenarios/baseline.yaml --days 1`` (dt 10 s, every model,
   recording on) as a whole process, timed from the start of the interpreter until it exits
   with ``summary.json`` and a finalised ``run.mcap``, started as from a shell: with the ROS 2
   wheels installed, their start-up hook re-runs the interpreter once to set the library path
   (``_ROS_WHEELS_BOOTSTRAP_COMPLETE`` is left out of its environment, so it does, as it does for
   a user); its stepping time (``run.wall_time_s``
   of ``summary.json``) and the per-component / per-observer breakdown of that time.  Twice on
   a fresh grid-cache folder (``EDTSIM_GRID_CACHE``): *cold* (builds the environment's day
   grids) and *cached* (a second run of the same dates, reading them).  With ``--tempest
   PATH``, TEMPEST's day (below) runs next to them and the ratios are printed.
2. **FMU** — the same day over the FMU transport against in-process (``bench_fmu.py``).
3. **ROS 2** — a fraction of the day over ROS 2 against in-process (``bench_ros2.py``).
4. **Any orbit** — the day at 1°, 51.6° and 97.8° (``bench_environment.py``: time and peak RSS).
5. **Long run** — 30 simulated days at 400 km, recording on: time, CPU, RSS and MCAP size at
   the end of every day (``bench_environment.py``, case ``long``).
6. **Sweep** — 16 one-day points serial, on 2 local workers and on ``dask scheduler`` +
   2 ``dask worker`` processes (``bench_sweep.py``).

The default measures what the issue asks (about 25–40 minutes on a loaded 2-core machine);
``--quick`` shortens sections 2–6 (0.1-day FMU and orbit days, 0.02-day ROS 2, 3 long days,
4 sweep points of 0.1 day) and keeps the day whole.  ``--skip`` leaves sections out, ``--json``
writes every figure to a file.  Timings are never asserted anywhere; each case runs in its
own process.

    .venv/bin/python benchmarks/suite.py [--tempest PATH] [--quick] [--skip ros2,sweep] [--json out.json]

TEMPEST, the C peer
-------------------
TEMPEST (a tethered-satellite simulator in C with f2c-translated IRI-90 and MSIS-86/MSISE-90,
version 1.97) is not part of edtsim and is not redistributed with it: its public sources are
at https://github.com/John-Auerbach/tempest-24.04.2 (a copy updated to build with GCC ≥ 10 on
Ubuntu 24.04).  That repository has no licence file (so no right to redistribute is granted;
the N3EMO orbit files in it say "may be freely distributed, provided this notice remains
intact"); fetch and build it yourself, outside this repository.  It needs gcc, make, and
f2c with its library (Debian/Ubuntu: ``apt-get install f2c fort77 libf2c2-dev``)::

    git clone https://github.com/John-Auerbach/tempest-24.04.2 /tmp/tempest
    cd /tmp/tempest
    # the repository carries objects, libraries and binaries built elsewhere: start clean
    find . -name '*.o' -delete; rm -f science/lib/x86_64/*.a bin/x86_64/* f2c/libf2c.a
    for d in strsp math attitude earth orbit solid; do make -C science/$d ARCH=x86_64; done
    make -C src ARCH=x86_64 INCDIRS=-I/tmp/tempest/science/include \\
        LIBDIRS=-L/tmp/tempest/science/lib/x86_64 FDEBUG=-fcommon ../bin/x86_64/tempest

(``FDEBUG=-fcommon``: the f2c-translated Fortran COMMON blocks are defined in several
objects, which GCC ≥ 10 refuses to link without ``-fcommon``; the repository's Makefile adds
it to the C files only.)  Then ``--tempest /tmp/tempest/bin/x86_64/tempest``: the suite runs
``tempest -f benchmarks/tempest_bare_day.params -nopshow -o OUT`` with ``TEMPEST_DATA`` set to
the repository's ``data/`` folder (``--tempest-data`` to change it; TEMPEST reads its IRI,
MSIS and solar-index tables from there).  That parameter file, written for edtsim, is the
*bare generator day*: one day at a 10 s step of a 20 km bare aluminium tether generating into
a load, on the baseline's orbit and date, every step written out.  TEMPEST solves the
tether's current by bisection between two bias guesses; steps where the bracket fails
(``BAD: Bounds for convergence inadequate``) skip the solve and would make it look faster,
so the suite counts them and says so (the file's bracket gives none).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import bench_baseline  # noqa: E402  (the sibling benchmarks, imported as modules)
import bench_environment  # noqa: E402
import bench_fmu  # noqa: E402
import bench_ros2  # noqa: E402
import bench_sweep  # noqa: E402

from edtsim.kernels import all_status as kernel_status  # noqa: E402

SECTIONS = ("day", "fmu", "ros2", "orbits", "long", "sweep")
TEMPEST_PARAMS = HERE / "tempest_bare_day.params"
#: set by the ROS 2 wheels' start-up hook once it has re-run the interpreter (this process has it)
ROS_WHEELS_GUARD = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"
#: (full, --quick) sizes of the sections
SIZES = {
    "fmu_days": (1.0, 0.1),
    "ros2_days": (0.1, 0.02),
    "orbit_days": (1.0, 0.1),
    "long_days": (30, 3),
    "sweep_points": (16, 4),
    "sweep_days": (1.0, 0.1),
}


def timed_process(cmd: list[str], env: dict[str, str], cwd: Path, log: Path) -> dict:
    """Run ``cmd`` to its end; its wall time, CPU time (user + system) and peak RSS, its own.

    The peak RSS is the child's ``VmHWM``, read every 10 ms while it runs (``ru_maxrss`` of a
    child would include this process's peak).  Its output goes to ``log``; a non-zero exit
    raises :class:`RuntimeError` with the log's tail.
    """
    peak = float("nan")
    with open(log, "wb") as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=out, stderr=subprocess.STDOUT)
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            hwm = bench_environment.status_mb("VmHWM", proc.pid)
            peak = hwm if hwm == hwm else peak
            time.sleep(0.01)
        wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        tail = log.read_text(errors="replace")[-3000:]
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}:\n{tail}")
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": peak}


def tempest_day(binary: Path, data: Path, work: Path, params: Path = TEMPEST_PARAMS) -> dict:
    """TEMPEST's bare generator day: process figures, output rows and failed current solves."""
    if not binary.is_file() or not os.access(binary, os.X_OK):
        raise FileNotFoundError(f"--tempest {binary}: not an executable file (see the docstring to build it)")
    if not (data / "CCIR10.ASC").is_file():
        raise FileNotFoundError(f"--tempest-data {data}: no CCIR10.ASC there (TEMPEST's data/ folder)")
    out, log = work / "tempest.out", work / "tempest.log"
    env = {**os.environ, "TEMPEST_DATA": str(data) + os.sep}
    r = timed_process([str(binary), "-f", str(params), "-nopshow", "-o", str(out)], env, work, log)
    rows = [ln for ln in out.read_text(errors="replace").splitlines() if ln.strip() and ln.lstrip()[0] not in "#!%"]
    r["rows"] = len(rows)
    r["failed_solves"] = log.read_text(errors="replace").count("Bounds for convergence inadequate")
    return r


def edtsim_day(out: Path, env: dict[str, str], days: float = 1.0) -> dict:
    """``edtsim run scenarios/baseline.yaml --days N`` as a process; its figures and ``summary.json``'s."""
    cmd = [sys.executable, "-m", "edtsim", "run", "scenarios/baseline.yaml", "--days", repr(days)]
    env = {k: v for k, v in env.items() if k != ROS_WHEELS_GUARD}  # the start-up a shell user gets
    r = timed_process([*cmd, "--out", str(out), "--quiet", "--overwrite"], env, ROOT, out.with_suffix(".log"))
    run = json.loads((out / "summary.json").read_text(encoding="utf-8"))["run"]
    mcap = out / "run.mcap"
    if run["status"] != "completed" or not mcap.is_file():
        raise RuntimeError(f"edtsim day in {out}: status {run['status']}, run.mcap present: {mcap.is_file()}")
    r.update(stepping_s=run["wall_time_s"], steps=run["steps_completed"], timings_s=run["timings_s"])
    r["mcap_mb"] = mcap.stat().st_size / 1e6
    return r


def measure_day(args: argparse.Namespace, env: dict[str, str]) -> dict:
    """TEMPEST's day (if given), edtsim's cold day and its cached re-run, ``--repeat`` times interleaved.

    Each kind keeps its fastest run (wall time); every edtsim pair starts on a fresh cache folder.
    """
    best: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="edtsim-bench-day-") as tmp:
        work = Path(tmp)
        for k in range(max(1, args.repeat)):
            runs = {}
            if args.tempest:
                runs["tempest"] = tempest_day(args.tempest, args.tempest_data, work)
            run_env = {**env, "EDTSIM_GRID_CACHE": str(work / f"grids-{k}")}
            runs["cold"] = edtsim_day(work / f"cold-{k}", run_env)
            runs["cached"] = edtsim_day(work / f"cached-{k}", run_env)
            for name, r in runs.items():
                _progress(f"day {k + 1}: {name} {r['wall_s']:.2f} s wall, {r['cpu_s']:.2f} s CPU")
                if name not in best or r["wall_s"] < best[name]["wall_s"]:
                    best[name] = r
    return best


def report_day(day: dict) -> list[str]:
    """The lines printed for :func:`measure_day`: the three runs side by side, the cold day's breakdown."""
    lines = [f"{'run':<34}{'wall s':>8}{'CPU s':>8}{'stepping s':>12}{'peak RSS MB':>13}{'× TEMPEST':>11}"]
    tempest = day.get("tempest")
    labels = {
        "tempest": "TEMPEST bare generator day",
        "cold": "edtsim day (process, cold cache)",
        "cached": "edtsim day (process, cached)",
    }
    for name, label in labels.items():
        r = day.get(name)
        if r is None:
            continue
        ratio = f"{r['wall_s'] / tempest['wall_s']:.2f}" if tempest else "—"
        stepping = f"{r['stepping_s']:.2f}" if "stepping_s" in r else "—"
        lines.append(
            f"{label:<34}{r['wall_s']:>8.2f}{r['cpu_s']:>8.2f}{stepping:>12}{r['peak_rss_mb']:>13.0f}{ratio:>11}"
        )
    if tempest:
        lines.append(
            f"TEMPEST wrote {tempest['rows']} rows; {tempest['failed_solves']} steps with a failed current solve"
            + (" (those skip the solve: TEMPEST's time is then too low)" if tempest["failed_solves"] else "")
        )
    else:
        lines.append("TEMPEST not given (--tempest PATH): no ratio")
    cold = day["cold"]
    lines.append(f"run.mcap {cold['mcap_mb']:.1f} MB; breakdown of the cold day's stepping:")
    lines += bench_baseline.breakdown(cold["timings_s"], cold["steps"])
    return lines


def targets(res: dict, quick: bool) -> list[tuple[str, str, str]]:
    """Rows ``(target, measured, verdict)`` of every target of issue 12 found in ``res``."""
    rows: list[tuple[str, str, str]] = []

    def row(target: str, value: float | None, fmt: str, ok: bool | None, note: str = "") -> None:
        shown = "not measured" if value is None else format(value, fmt) + note
        rows.append((target, shown, "—" if ok is None else "met" if ok else "NOT met"))

    day = res.get("day")
    if day:
        t, c, w = day.get("tempest"), day["cold"], day["cached"]
        for label, r, bound in (("day, whole process", c, 0.5), ("cached re-run", w, 0.3)):
            ratio = r["wall_s"] / t["wall_s"] if t else None
            row(f"{label} ≤ {bound}× TEMPEST", ratio, ".2f", None if ratio is None else ratio <= bound, "×")
        row("day, stepping ≤ 1.5 s", c["stepping_s"], ".2f", c["stepping_s"] <= 1.5, " s")
        row("day, whole process (s)", c["wall_s"], ".2f", None, f" s (TEMPEST {t['wall_s']:.2f} s)" if t else " s")
    if "fmu" in res:
        f = res["fmu"]
        row(f"FMU ≤ 1.5× in-process ({f['days']:g} day)", f["ratio_run"], ".2f", f["ratio_run"] <= 1.5, "×")
    if "ros2" in res:
        r = res["ros2"]
        if "error" in r:
            rows.append(
                ("ROS 2 ≥ 2000× real time (its own issue)", "failed: " + r["error"].splitlines()[0][:60], "NOT met")
            )
        else:
            row(
                "ROS 2 ≥ 2000× real time (its own issue)",
                r["rtf"],
                ",.0f",
                r["rtf"] >= 2000,
                f"× ({r['ratio']:.1f}× in-process)",
            )
    orbits = res.get("orbits")
    if orbits:
        eq = orbits["equator"]
        for name, label in (("iss", "51.6°"), ("sso", "97.8°")):
            ratio = orbits[name]["cpu_s"] / eq["cpu_s"]
            row(f"day at {label} ≤ 1.3× equatorial (CPU)", ratio, ".2f", ratio <= 1.3, "×")
        peak = max(r["peak_rss_mb"] for r in orbits.values())
        row("peak RSS ≤ 400 MB (1°, 51.6°, 97.8°)", peak, ".0f", peak <= 400, " MB")
    if "long" in res:
        f = bench_environment.long_figures(res["long"])
        for kind in ("CPU", "wall"):
            trend = f["cpu_trend" if kind == "CPU" else "wall_trend"]
            if trend["met"] is not None:
                row(
                    f"{f['days']} days: {kind} per day ≤ first day's",
                    trend["median"],
                    ".2f",
                    trend["met"],
                    f"× (median), fitted end {trend['end']:.2f}×, worst day {trend['worst']:.2f}×",
                )
        growth = f["rss_growth"]
        row(
            f"{f['days']} days: RSS growth day 2 → last ≤ 5 %",
            None if growth != growth else 100 * growth,
            "+.1f",
            None if growth != growth else growth <= 0.05,
            " %",
        )
        per_day = f["mcap_mb_per_day"]
        row("MCAP size per day (printed)", sum(per_day) / len(per_day) if per_day else None, ".1f", None, " MB")
    if "sweep" in res:
        s = res["sweep"]
        size = f"{s['points']}×{s['days']:g} d"
        row(f"sweep ≥ 1.8× serial on 2 workers ({size})", s["speedup_local"], ".2f", s["speedup_local"] >= 1.8, "×")
        same = all(s["same"].values())
        rows.append(
            (
                f"sweep: local and dask-process results = serial ({size})",
                "identical" if same else "DIFFERENT",
                "met" if same else "NOT met",
            )
        )
    if quick:
        rows.append(("(--quick: sections 2–6 shortened)", "", ""))
    return rows


def _progress(msg: str) -> None:
    print(f"  [{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def _section(title: str, lines: list[str]) -> None:
    print(f"\n=== {title} ===")
    print("\n".join(lines), flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tempest", type=Path, help="TEMPEST binary (see the docstring to build it)")
    ap.add_argument("--tempest-data", type=Path, help="TEMPEST's data folder (default: ../../data from the binary)")
    ap.add_argument("--quick", action="store_true", help="shorten sections 2–6 (the day stays whole)")
    ap.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="runs of the day, FMU and orbit sections, interleaved; fastest (orbits: least CPU) kept",
    )
    ap.add_argument("--skip", default="", help=f"comma-separated sections to leave out: {','.join(SECTIONS)}")
    ap.add_argument("--json", type=Path, help="also write every figure to this file")
    args = ap.parse_args(argv)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    if skip - set(SECTIONS):
        ap.error(f"--skip: unknown {sorted(skip - set(SECTIONS))}; allowed: {', '.join(SECTIONS)}")
    if args.tempest:
        args.tempest = args.tempest.resolve()
        args.tempest_data = (args.tempest_data or args.tempest.parent.parent.parent / "data").resolve()
        if not args.tempest.is_file():
            ap.error(f"--tempest {args.tempest}: no such file (see the docstring to build TEMPEST)")
    size = {k: v[1] if args.quick else v[0] for k, v in SIZES.items()}
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    # ROS 2 traffic stays on this machine; a domain of its own unless the caller chose one
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 101))

    load = os.getloadavg()[0]
    print(
        f"edtsim benchmark suite (issue 12): {os.cpu_count()} cores, load {load:.2f}, Python {sys.version.split()[0]}"
    )
    res: dict = {"quick": args.quick, "sizes": size, "load_at_start": load, "kernels": kernel_status()}
    for name, why in res["kernels"].items():
        print(f"  kernel {name}: {why}")
    if "day" not in skip:
        _progress("the day: TEMPEST, edtsim cold, edtsim cached")
        res["day"] = measure_day(args, env)
        _section("one simulated day (baseline, dt 10 s, recording on), whole processes", report_day(res["day"]))
    if "fmu" not in skip:
        _progress(f"FMU transport, {size['fmu_days']:g} day")
        res["fmu"] = bench_fmu.measure("baseline", size["fmu_days"], args.repeat)
        _section("FMU transport against in-process", bench_fmu.report(res["fmu"]))
    if "ros2" not in skip:
        _progress(f"ROS 2 transport, {size['ros2_days']:g} day")
        try:
            res["ros2"] = bench_ros2.measure("baseline", size["ros2_days"])
            _section("ROS 2 transport against in-process", bench_ros2.report(res["ros2"]))
        except RuntimeError as exc:
            res["ros2"] = {"error": str(exc)}
            _section("ROS 2 transport against in-process", [f"failed: {exc}"])
    if "orbits" not in skip:
        _progress(f"orbits 1°, 51.6°, 97.8°, {size['orbit_days']:g} day each")
        res["orbits"] = bench_environment.measure(["equator", "iss", "sso"], size["orbit_days"], repeat=args.repeat)
        _section(
            "any orbit (grid cache off)", bench_environment.report_cases(res["orbits"], size["orbit_days"], args.repeat)
        )
    if "long" not in skip:
        _progress(f"long run, {size['long_days']} days at 400 km")
        res["long"] = bench_environment.measure(["long"], long_days=size["long_days"])["long"]
        _section("long run", bench_environment.report_long(res["long"]))
    if "sweep" not in skip:
        _progress(f"sweep, {size['sweep_points']} points × {size['sweep_days']:g} day")
        res["sweep"] = bench_sweep.measure(size["sweep_points"], size["sweep_days"], 2)
        _section("sweep scaling", bench_sweep.report(res["sweep"]))

    rows = targets(res, args.quick)
    w = max(len(r[0]) for r in rows) + 2
    v = max(len(r[1]) for r in rows) + 2
    _section(
        f"targets of issue 12 (load {os.getloadavg()[0]:.2f} at the end)",
        [f"{'target':<{w}}{'measured':<{v}}verdict", *(f"{t:<{w}}{m:<{v}}{ok}" for t, m, ok in rows)],
    )
    if args.json:
        args.json.write_text(json.dumps(res, indent=1, default=str), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
