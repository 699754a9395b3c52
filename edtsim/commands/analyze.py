"""``edtsim analyze``: the thesis's static analyses (deflection, cooling, power systems).

Each subcommand prints a table (aligned columns with units), writes it as ``table.csv`` and
writes PNG figures into ``--out`` (default ``runs/analyze-<name>/``).  See
docs/static-analyses.md for the equations, FLAG choices and the thesis figures.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

from edtsim.exitcodes import EXIT_BAD_INPUT

DESCRIPTION = """Static analyses of the thesis (no orbit simulation):
  deflection     static tether deflection over end mass and current (eqs 86-96, Fig. 30)
  cooling        superconducting-tether cooling over flow velocity and jacket size (eqs 104-110, Fig. 32)
  power-systems  solar array + battery / + fuel cell systems for the same power (eqs 114-118, §5.8),
                 optionally against a tether run's summary.json"""

EPILOG = """examples:
  edtsim analyze deflection
  edtsim analyze deflection --end-mass 100 300 500 --current 10 --bare-length 20000
  edtsim analyze cooling --velocity 1 2 5 10 --jacket-radius 0.003 0.005 0.01
  edtsim analyze cooling --inlet-temperature 50 --out runs/cooling-50K
  edtsim analyze power-systems --power 10 20 25 --summary runs/mixed-20kW/summary.json"""

CSV_FILE = "table.csv"


def _out_dir(args, name: str) -> Path:
    return Path(args.out) if args.out else Path("runs") / f"analyze-{name}"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--out", metavar="DIR", help="output directory for table.csv and the PNGs (default: runs/analyze-NAME/)"
    )
    p.add_argument("--no-plots", action="store_true", help="print and write the table only")


def _subcommand(sub, name: str, func: Callable[[argparse.Namespace], int], **texts: str) -> argparse.ArgumentParser:
    """One analysis subcommand: ``texts`` are help, description and epilog (kept as written)."""
    p = sub.add_parser(name, formatter_class=argparse.RawDescriptionHelpFormatter, **texts)
    p.set_defaults(func=func)
    return p


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "analyze",
        help="static analyses: deflection, cooling, power-systems",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.set_defaults(func=_no_analysis, _analyze_parser=p)
    sub = p.add_subparsers(dest="analysis", metavar="ANALYSIS")

    d = _subcommand(
        sub,
        "deflection",
        _deflection,
        help="static tether deflection (eqs 86-96, FLAGs D1-D6, Fig. 30)",
        description="Tip deflection, base angle and deflection shapes of a tether under a uniform "
        "(insulated) or partly bare (quadratic) electrodynamic load, over end mass and current. "
        "Shapes: panel (a) every end mass at the first current, panel (b) every current at the first end mass.",
        epilog="examples:\n  edtsim analyze deflection --end-mass 100 500 --current 10\n"
        "  edtsim analyze deflection --end-mass 300 --current 150 --bare-length 20000   # fully bare",
    )
    d.add_argument("--end-mass", type=float, nargs="+", default=[100.0, 300.0, 500.0], metavar="KG", help="end masses")
    d.add_argument("--current", type=float, nargs="+", default=[10.0, 5.0, 2.0], metavar="A", help="currents")
    d.add_argument(
        "--bare-length",
        type=float,
        default=0.0,
        metavar="M",
        help="bare length at the tip end (0 = fully insulated, uniform load; = L: fully bare)",
    )
    d.add_argument("--length", type=float, default=20e3, metavar="M", help="tether length L (default 20000)")
    d.add_argument("--tether-mass", type=float, default=175.0, metavar="KG", help="tether mass M_t (default 175)")
    d.add_argument("--altitude-km", type=float, default=300.0, metavar="KM", help="circular orbit altitude (Omega)")
    d.add_argument("--omega2", type=float, metavar="1/S2", help="orbital rate squared, instead of --altitude-km")
    d.add_argument(
        "--force-per-amp",
        type=float,
        default=3e-5,
        metavar="N/(M A)",
        help="electrodynamic force per length and ampere, B_perp (default 3e-5; FLAG D6)",
    )
    _common(d)

    c = _subcommand(
        sub,
        "cooling",
        _cooling,
        help="superconducting tether cooling (eqs 104-110, FLAGs S1-S5, Fig. 32)",
        description="Coolant outlet temperature (eq. 107), pressure drop (eq. 109), pump power (eq. 110), "
        "mass flow and hoop stress of an actively cooled superconducting tether, over flow velocity and "
        "jacket inner radius.  Heat input: the worst case of the thermal model (eqs 99-101) unless "
        "--heat-flux or --background-temperature is given.",
        epilog="examples:\n  edtsim analyze cooling --velocity 2 --jacket-radius 0.005\n"
        "  edtsim analyze cooling --inlet-temperature 50 --velocity 1 2 5 10",
    )
    c.add_argument("--velocity", type=float, nargs="+", default=[1.0, 2.0, 5.0, 10.0], metavar="M/S", help="velocities")
    c.add_argument(
        "--jacket-radius",
        type=float,
        nargs="+",
        default=[0.003, 0.005, 0.0075, 0.01],
        metavar="M",
        help="jacket inner radii R_i",
    )
    c.add_argument("--inlet-temperature", type=float, default=77.0, metavar="K", help="coolant inlet T_i (default 77)")
    c.add_argument("--wire-radius", type=float, default=1e-3, metavar="M", help="superconductor radius R_w (1e-3)")
    c.add_argument("--thickness", type=float, default=1e-3, metavar="M", help="jacket wall thickness t (1e-3)")
    c.add_argument("--length", type=float, default=20e3, metavar="M", help="tether length L (20000)")
    c.add_argument("--altitude-km", type=float, default=300.0, metavar="KM", help="altitude (Omega, heat flux)")
    c.add_argument("--omega2", type=float, metavar="1/S2", help="orbital rate squared, instead of --altitude-km")
    c.add_argument("--heat-flux", type=float, metavar="W/M2", help="absorbed heat per outer area (default: worst case)")
    c.add_argument("--background-temperature", type=float, metavar="K", help="T_BK of eq. 104d instead of a flux")
    c.add_argument("--pump-efficiency", type=float, default=0.5, metavar="ETA", help="pump efficiency (0.5)")
    c.add_argument("--density", type=float, default=807.0, metavar="KG/M3", help="coolant density (LN2 807)")
    c.add_argument("--viscosity", type=float, default=1.58e-4, metavar="PA_S", help="coolant viscosity (1.58e-4)")
    c.add_argument("--prandtl", type=float, default=2.31, metavar="PR", help="coolant Prandtl number (2.31)")
    c.add_argument("--specific-heat", type=float, default=2040.0, metavar="J/(KG K)", help="coolant C_p (2040)")
    c.add_argument(
        "--prandtl-exponent", type=float, default=-0.6, metavar="X", help="Pr exponent in C_f, eq. 108b (FLAG S3: -0.6)"
    )
    _common(c)

    s = _subcommand(
        sub,
        "power-systems",
        _power_systems,
        help="solar array + battery / fuel cell systems (eqs 114-118, FLAGs P1-P4)",
        description="Masses of a solar array + battery and a solar array + fuel cell/electrolyser (FCE) system "
        "delivering the same continuous power, optionally compared with the tether system of a run "
        "(its summary.json: mixed.load_power_W or power.delivered_W, mass.*).",
        epilog="examples:\n  edtsim analyze power-systems --power 20 25\n"
        "  edtsim analyze power-systems --summary runs/mixed-20kW/summary.json",
    )
    s.add_argument("--power", type=float, nargs="+", default=[10.0, 20.0, 25.0], metavar="KW", help="powers in kW")
    s.add_argument("--summary", metavar="PATH", help="summary.json of a tether run (mixed mode or generator)")
    s.add_argument(
        "--eta-cr-battery", type=float, default=0.9, metavar="ETA", help="battery charge/discharge ratio (0.9)"
    )
    s.add_argument(
        "--eta-cr-fce", type=float, default=0.69, metavar="ETA", help="FCE voltage ratio eta_CR (FLAG P4: 0.69)"
    )
    _common(s)


def _no_analysis(args) -> int:
    args._analyze_parser.print_help(sys.stderr)
    return EXIT_BAD_INPUT


def _finish(args, name: str, table, plots: Callable[[Path], Iterable[Path]]) -> int:
    """Print the table, write it as ``table.csv`` and (unless ``--no-plots``) ``plots(out)`` into ``--out``."""
    out = _out_dir(args, name)
    print(table.format())
    csv_path = table.write_csv(out / CSV_FILE)
    files = [csv_path] + ([] if args.no_plots else list(plots(out)))
    print("\nwrote: " + ", ".join(str(f) for f in files), file=sys.stderr)
    return 0


def _deflection(args) -> int:
    from edtsim.static_analyses import (  # lazy: CLI start-up (edtsim --help)
        DeflectionSetup,
        deflection_plots,
        deflection_table,
    )

    setup = DeflectionSetup(
        length=args.length,
        tether_mass=args.tether_mass,
        altitude=args.altitude_km * 1e3,
        omega2=args.omega2,
        bare_length=args.bare_length,
        force_per_amp=args.force_per_amp,
    )
    table = deflection_table(args.end_mass, args.current, setup)
    return _finish(args, "deflection", table, lambda out: deflection_plots(out, args.end_mass, args.current, setup))


def _cooling(args) -> int:
    from components.models.cooling import Coolant  # lazy: CLI start-up (edtsim --help)
    from edtsim.static_analyses import CoolingSetup, cooling_plots, cooling_table  # lazy: CLI start-up (edtsim --help)

    coolant = Coolant(
        name="LN2"
        if (args.density, args.viscosity, args.prandtl, args.specific_heat) == (807.0, 1.58e-4, 2.31, 2040.0)
        else "coolant",
        density=args.density,
        viscosity=args.viscosity,
        prandtl=args.prandtl,
        specific_heat=args.specific_heat,
        source="command line",
    )
    setup = CoolingSetup(
        wire_radius=args.wire_radius,
        thickness=args.thickness,
        length=args.length,
        inlet_temperature=args.inlet_temperature,
        altitude=args.altitude_km * 1e3,
        omega2=args.omega2,
        heat_flux=args.heat_flux,
        background_temp=args.background_temperature,
        coolant=coolant,
        pump_efficiency=args.pump_efficiency,
        prandtl_exponent=args.prandtl_exponent,
    )
    table = cooling_table(args.velocity, args.jacket_radius, setup)
    return _finish(args, "cooling", table, lambda out: cooling_plots(out, args.velocity, args.jacket_radius, setup))


def _power_systems(args) -> int:
    from edtsim.static_analyses import (  # lazy: CLI start-up (edtsim --help)
        load_summary,
        power_systems_plots,
        power_systems_table,
    )

    powers = [kw * 1e3 for kw in args.power]
    summary = load_summary(args.summary) if args.summary else None
    source = str(args.summary) if args.summary else "summary"
    etas = {"eta_cr_battery": args.eta_cr_battery, "eta_cr_fce": args.eta_cr_fce}
    table = power_systems_table(powers, summary, source, **etas)
    return _finish(args, "power-systems", table, lambda out: power_systems_plots(out, powers, summary, source, **etas))
