"""``edtsim node NAME``: run one component as a ROS 2 node speaking the lockstep protocol.

Also the helpers ``edtsim run`` uses for its ROS 2 options (``--external``, ``--ros-domain-id``,
``--ros-step-timeout``, ``--ros-external-timeout``): :func:`add_run_arguments` and
:func:`run_transport_options`.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path
from typing import Any

from components.contract import FieldProblem
from edtsim.exitcodes import EXIT_BAD_INPUT, EXIT_OK

DESCRIPTION = """Run one component (orbit, environment, controller, tether, power) as a ROS 2 node.
The node publishes every declared output on NS/NAME/<output> (NS = --namespace, default
/edt), is stepped by the orchestrator of `edtsim run --transport ros2` through NS/NAME/step
(sensor_msgs/JointState) and answers on NS/NAME/state (docs/ros2-protocol.md).  Its ROS
parameters are the component's declared parameters (read-only, validated); give them with
--scenario/--set, --params-file or after --ros-args.  Start it by hand and run the graph with
`--external NAME` to attach it; it serves one run after the other until Ctrl-C.

node options (after NAME):
  --namespace NS        namespace of the run to join (default /edt)
  --params-file FILE    ROS 2 parameters YAML (repeatable; -p after --ros-args overrides)
  --match-timeout S     at the init trigger, wait at most S s for the orchestrator's readers
                        of state and error (default 10; the signal topics are never waited for)
  --prepare-until T     at the init trigger, prepare the steps up to simulation time T s
                        (the environment builds its day grids; default 0 = none)
  --describe            print the topics, message layouts and parameters, then exit"""

EPILOG = """examples:
  edtsim node tether --scenario short --set tether.length_km=15   # the scenario's parameters
  edtsim node tether --params-file tether.yaml
  edtsim node controller --ros-args -p strategy:=limited -p power_upper:=15000.0
  edtsim node orbit --describe                     # topics, trigger layout, parameters
  ROS_DOMAIN_ID=7 edtsim node power"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "node",
        help="run one component as a ROS 2 node",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        add_help=False,
    )
    p.add_argument("name", metavar="NAME", nargs="?", help="component name")
    p.add_argument("--scenario", metavar="SCENARIO", help="take the parameters from this scenario (file or name)")
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="scenario override"
    )
    p.add_argument("rest", nargs=argparse.REMAINDER, help="node options (--params-file, --describe, --ros-args …)")
    p.add_argument("-h", "--help", action="store_true", help="show this help (and the node's options with NAME)")
    p.set_defaults(func=main, _node_parser=p)


def main(args) -> int:
    if args.name is None:
        args._node_parser.print_help()
        return EXIT_OK if args.help else EXIT_BAD_INPUT
    from edtsim import gridcache  # lazy: CLI start-up (edtsim --help)
    from edtwire.loader import load_component_class  # lazy: CLI start-up (edtsim --help)
    from ros2_nodes.node import main as node_main  # lazy: CLI start-up (edtsim --help)

    cls = load_component_class(args.name)  # EdtsimError → exit 2 with the list of names
    gridcache.install()  # the day grids persist between runs, as in-process (edtsim/gridcache.py)
    rest = list(args.rest) + (["--help"] if args.help else [])
    # --scenario / --set may also follow NAME (before any --ros-args)
    cut = rest.index("--ros-args") if "--ros-args" in rest else len(rest)
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--scenario")
    pre.add_argument("--set", dest="overrides", action="append", default=[])
    known, unknown = pre.parse_known_args(rest[:cut])
    args.scenario = known.scenario or args.scenario
    args.overrides = [*args.overrides, *known.overrides]
    rest = [*unknown, *rest[cut:]]
    if args.scenario is None and args.overrides:
        from edtsim.scenario import ScenarioError  # lazy: CLI start-up (edtsim --help)

        raise ScenarioError([FieldProblem("--set", args.overrides, "needs --scenario SCENARIO")])
    if args.scenario is None:
        return node_main([f"edtsim node {args.name}", *rest], component=cls)
    from edtsim.scenario import find_scenario, load_scenario  # lazy: CLI start-up (edtsim --help)
    from edtsim.transports.ros2 import params_file_text  # lazy: CLI start-up (edtsim --help)
    from ros2_nodes.node import NAMESPACE  # lazy: CLI start-up (edtsim --help)

    scenario = load_scenario(find_scenario(args.scenario), overrides=args.overrides)
    with tempfile.TemporaryDirectory(prefix="edtsim-node-") as tmp:
        path = Path(tmp) / f"{args.name}.params.yaml"
        path.write_text(
            params_file_text(f"{_namespace_of(rest, NAMESPACE)}/{args.name}", scenario.params_of(args.name))
        )
        # the scenario's values first: a --params-file or -p of the user's overrides them
        return node_main([f"edtsim node {args.name}", "--params-file", str(path), *rest], component=cls)


def _namespace_of(rest: list[str], default: str) -> str:
    """The ``--namespace`` among the node options (the params file names the node by it)."""
    from ros2_nodes.protocol import check_namespace  # lazy: CLI start-up (edtsim --help)

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--namespace", default=default)
    known, _ = pre.parse_known_args(rest[: rest.index("--ros-args")] if "--ros-args" in rest else rest)
    return check_namespace(known.namespace)


# --------------------------------------------------------------------------------------
# ROS 2 options of `edtsim run`
# --------------------------------------------------------------------------------------


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ROS 2 transport options to the ``edtsim run`` parser."""
    g = parser.add_argument_group("ROS 2 transport (--transport ros2)")
    g.add_argument(
        "--external",
        nargs="+",
        default=[],
        metavar="NAME",
        help="components served by nodes started elsewhere (hardware in the loop); the run waits for them "
        "('all' for every component)",
    )
    g.add_argument("--ros-domain-id", type=int, metavar="ID", help="ROS_DOMAIN_ID (default: the environment's)")
    g.add_argument(
        "--ros-step-timeout",
        type=float,
        metavar="S",
        help="a node silent for S s during a step (no state, no error, no heartbeat) is hung (3)",
    )
    g.add_argument(
        "--ros-external-timeout", type=float, metavar="S", help="wait at most S s for the external nodes (60)"
    )
    g.add_argument(
        "--ros-composed",
        action="store_true",
        help="one process serves every node (like a component container) instead of one process per node",
    )
    g.add_argument(
        "--namespace",
        metavar="NS",
        help="ROS namespace of the run (default /edt): runs with different namespaces share a ROS_DOMAIN_ID; "
        "a namespace another run's orchestrator holds is refused",
    )


def run_transport_options(args) -> dict[str, Any]:
    """Transport options for :func:`edtsim.transports.ros2.make_handles` from the parsed arguments."""
    opts: dict[str, Any] = {}
    if getattr(args, "external", None):
        opts["external"] = list(args.external)
    if getattr(args, "ros_domain_id", None) is not None:
        opts["domain_id"] = args.ros_domain_id
    if getattr(args, "ros_step_timeout", None) is not None:
        opts["step_timeout_s"] = args.ros_step_timeout
    if getattr(args, "ros_external_timeout", None) is not None:
        opts["external_timeout_s"] = args.ros_external_timeout
    if getattr(args, "namespace", None) is not None:
        opts["namespace"] = args.namespace
    if getattr(args, "ros_composed", False):
        opts["composed"] = True
    if opts and getattr(args, "transport", "ros2") != "ros2":
        from edtsim.transports.ros2 import Ros2TransportError  # lazy: a run on another transport never loads ROS 2

        raise Ros2TransportError(f"{', '.join(sorted(opts))}: ROS 2 options need --transport ros2")
    return opts
