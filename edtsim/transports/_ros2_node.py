"""One component node as the application starts it: :mod:`ros2_nodes.node` plus the day-grid disk cache.

``python -m edtsim.transports._ros2_node --component-class NAME|MODULE:CLASS [node options]
[--ros-args …]`` is what :class:`~edtsim.transports.ros2.Ros2Graph` starts for each
component (``edtsim node NAME`` does the same): the generic node of :mod:`ros2_nodes.node`
(same options, same protocol) whose process reads and writes the environment's day grids in
the disk cache of :mod:`edtsim.gridcache` (``EDTSIM_GRID_CACHE``), as an in-process run does.
So a ROS 2 run of dates built before does not rebuild their PyIRI/NRLMSIS grids at its init
trigger.  The adapter itself (``python -m ros2_nodes.NAME``) depends on no application code
and keeps its grids in memory.
"""

from __future__ import annotations

from collections.abc import Sequence

from edtsim import gridcache
from ros2_nodes.node import main as node_main


def main(args: Sequence[str] | None = None) -> int:
    """``args``: a full argv (program name first; ``None`` = ``sys.argv``)."""
    gridcache.install()
    return node_main(args)


if __name__ == "__main__":
    raise SystemExit(main())
