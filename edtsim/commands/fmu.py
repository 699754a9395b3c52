"""``edtsim build-fmus`` and ``edtsim export-ssp``: the components as FMI 2.0 FMUs and an SSP system."""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from components.contract import EdtsimError
from edtsim.exitcodes import EXIT_OK

BUILD_DESCRIPTION = """Build the five components as FMI 2.0 co-simulation FMUs (pythonfmu):
DIR/Orbit.fmu, Environment.fmu, Controller.fmu, Tether.fmu, Power.fmu.  Each FMU carries the
component source in its resources; at run time it needs a CPython of the same minor version
with numpy, scipy, PyIRI and pymsis (docs/fmu.md).  Every FMU is checked with
fmpy.validation.validate_fmu."""

BUILD_EPILOG = """examples:
  edtsim build-fmus
  edtsim build-fmus --out /tmp/fmus
  fmpy info fmus/Tether.fmu"""

SSP_DESCRIPTION = """Write an SSP 1.0 package that standard SSP masters run as it is:
SystemStructure.ssd (the five FMUs, every connection, a connector for every bound parameter,
the scenario's parameter values and the inputs every component is initialised with at t0 as
parameter bindings, units, default experiment, an annotation with the step and the master
algorithm, Jacobi) and the FMUs under resources/, built for this scenario: their start values
are the bound values, so a master that applies no binding runs the same system, and they know
the inputs of the first Jacobi step (every source's output at t0), so a master that starts its
connectors at zero (fmpy's) computes the Jacobi result.  Results equal `edtsim run SCENARIO
--transport fmu --master jacobi` (docs/fmu.md).  SCENARIO is a path or a library name (default:
baseline)."""

SSP_EPILOG = """examples:
  edtsim export-ssp
  edtsim export-ssp baseline --out baseline.ssp --set tether.length_km=15
  python -c "from fmpy.ssp.simulation import simulate_ssp as f; print(f('system.ssp', stop_time=600, step_size=10))"
"""


def register(subparsers) -> None:
    b = subparsers.add_parser(
        "build-fmus",
        help="build the five components as FMI 2.0 co-simulation FMUs",
        description=BUILD_DESCRIPTION,
        epilog=BUILD_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    b.add_argument("--out", metavar="DIR", default="fmus-build", help="output folder (default: ./fmus-build)")
    b.add_argument("--no-validate", action="store_true", help="skip the fmpy validation of the built FMUs")
    b.set_defaults(func=build_main)

    s = subparsers.add_parser(
        "export-ssp",
        help="write an SSP 1.0 package of the five FMUs for a scenario",
        description=SSP_DESCRIPTION,
        epilog=SSP_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    s.add_argument("scenario", nargs="?", metavar="SCENARIO", help="scenario file or name (default: baseline)")
    s.add_argument("--out", metavar="FILE", default="system.ssp", help="SSP file to write (default: ./system.ssp)")
    s.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field, dotted path (tether.length_km=15); repeatable",
    )
    s.add_argument(
        "--no-initial-inputs",
        action="store_true",
        help="do not bind the consistent inputs at t0 (computed by an in-process initialisation)",
    )
    s.set_defaults(func=ssp_main)


class FmuValidationError(EdtsimError, RuntimeError):
    """A built FMU did not pass fmpy's validation."""


def validate(paths) -> None:
    """Raise :class:`FmuValidationError` listing every problem fmpy finds in the FMUs."""
    from fmpy.validation import validate_fmu  # lazy: heavy, only for --validate

    problems = [f"{Path(p).name}: {msg}" for p in paths for msg in validate_fmu(str(p))]
    if problems:
        raise FmuValidationError("FMU validation failed:\n" + "\n".join(f"  - {p}" for p in problems))


def build_main(args) -> int:
    from fmus.build import build_fmus  # lazy: CLI start-up (edtsim --help)

    t0 = time.perf_counter()
    paths = build_fmus(args.out)
    if not args.no_validate:
        validate(paths.values())
    for name, p in paths.items():
        print(f"{name:<12} {p}")
    print(f"built {len(paths)} FMUs in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return EXIT_OK


def initial_inputs(scenario, classes) -> tuple[dict[str, dict], dict[str, dict]]:
    """The inputs each component is initialised with at t0, and the inputs of the first Jacobi step.

    Initialisation (in-process, no step) goes in dependency order: the ``y(t0)`` of the
    components initialised before, the declared start of the outputs of those after (the
    feedback paths), exactly as the orchestrator does.  The first step under the Jacobi master
    then gives every input its source's ``y(t0)``.
    """
    from edtsim.orchestrator import Orchestrator, connection_graph  # lazy: CLI start-up (edtsim --help)
    from edtsim.runtypes import JACOBI  # lazy: CLI start-up (edtsim --help)
    from edtsim.transports.inprocess import make_handles  # lazy: CLI start-up (edtsim --help)

    handles = make_handles(scenario, classes=classes)
    Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=0, master=JACOBI).run()
    init = {name: dict(h.component.inputs) for name, h in handles.items()}
    y0 = {name: h.component.get_outputs() for name, h in handles.items()}
    first: dict[str, dict] = {name: {} for name in handles}
    for c in connection_graph(classes):
        first[c.consumer][c.input] = y0[c.producer][c.output]
    return init, first


def export_ssp(scenario, out: str | Path, with_initial_inputs: bool = True) -> Path:
    """Write the SSP of ``scenario`` to ``out``, with FMUs built for it (see SSP_DESCRIPTION)."""
    from components.registry import component_classes  # lazy: CLI start-up (edtsim --help)
    from edtsim.orchestrator import connection_graph  # lazy: CLI start-up (edtsim --help)
    from edtsim.runtypes import JACOBI  # lazy: CLI start-up (edtsim --help)
    from fmus.build import build_fmu  # lazy: CLI start-up (edtsim --help)
    from fmus.native import ShimBuild  # lazy: CLI start-up (edtsim --help)
    from fmus.ssp import write_ssp  # lazy: CLI start-up (edtsim --help)

    classes = component_classes()
    classes = {name: classes[name] for name in scenario.components}
    links = [(c.consumer, c.input, c.producer, c.output) for c in connection_graph(classes)]
    parameters = {name: scenario.params_of(name) for name in scenario.components}
    inputs, first_step = initial_inputs(scenario, classes)
    options = dict(
        parameters=parameters,
        initial_inputs=inputs if with_initial_inputs else None,
        connections=links,
        name=scenario.name,
        description=scenario.description or f"edtsim scenario {scenario.name}",
        parameter_set_name=scenario.name,
        start_time=0.0,
        stop_time=scenario.end_s,
        step_size=scenario.dt_s,
        master=JACOBI,
    )
    with tempfile.TemporaryDirectory(prefix="edtsim-ssp-") as tmp, ShimBuild() as shim:
        fmus = {
            name: build_fmu(
                cls,
                tmp,
                shim=shim,
                defaults={**parameters[name], **inputs[name]},
                first_step_inputs=first_step[name],
                description=f"edtsim component {name}, configured for scenario {scenario.name} (SSP export)",
            )
            for name, cls in classes.items()
        }
        return write_ssp(out, fmus, classes, **options)


def ssp_main(args) -> int:
    from edtsim.scenario import find_scenario, load_scenario  # lazy: CLI start-up (edtsim --help)

    scenario = load_scenario(find_scenario(args.scenario), overrides=args.overrides)
    path = export_ssp(scenario, args.out, with_initial_inputs=not args.no_initial_inputs)
    print(path)
    return EXIT_OK
