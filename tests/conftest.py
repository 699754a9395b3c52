"""Session-wide test set-up.

* ROS 2 stays on this machine: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, and a ROS_DOMAIN_ID
  unique to this test session (claimed with a file lock, :func:`_claim_domain_id`) so parallel
  sessions never meet.
* In CI (``CI`` set) the ROS 2 and FMU tool chains must be present: a missing rclpy,
  fmpy or pythonfmu fails the session loudly instead of skipping those tests.
"""

from __future__ import annotations

import atexit
import importlib.util
import os
import shutil
import tempfile
from pathlib import Path

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
#: 1..101: valid for Fast DDS on Linux (ports below 65535), never the default 0
DOMAIN_IDS = range(1, 102)
_domain_lock = None  # the open lock file of the claimed domain: held until the session exits


def _claim_domain_id() -> int:
    """A ROS_DOMAIN_ID no other test session on this machine holds: an exclusive ``flock`` on
    ``$TMP/edtsim-test-domains/<id>.lock``, tried from a pid-derived start (the kernel drops the
    lock when the session ends, even killed).  Without fcntl (Windows): the pid-derived id."""
    global _domain_lock
    start = os.getpid() % len(DOMAIN_IDS)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        return DOMAIN_IDS[start]
    folder = Path(tempfile.gettempdir()) / "edtsim-test-domains"
    folder.mkdir(mode=0o1777, exist_ok=True)
    for k in range(len(DOMAIN_IDS)):
        domain = DOMAIN_IDS[(start + k) % len(DOMAIN_IDS)]
        try:
            f = open(folder / f"{domain}.lock", "a")  # noqa: SIM115 - held open for the session
        except OSError:  # another user's file we may not open: that domain is theirs
            continue
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _domain_lock = f
        return domain
    raise pytest.UsageError(f"every ROS_DOMAIN_ID in {DOMAIN_IDS} is held by another test session")


if "EDTSIM_TEST_DOMAIN_ID" not in os.environ:
    os.environ["EDTSIM_TEST_DOMAIN_ID"] = str(_claim_domain_id())
os.environ["ROS_DOMAIN_ID"] = os.environ["EDTSIM_TEST_DOMAIN_ID"]
# the environment's grid cache of the session: a fresh folder, never the user's ~/.cache
os.environ["EDTSIM_GRID_CACHE"] = tempfile.mkdtemp(prefix="edtsim-test-grids-")
atexit.register(shutil.rmtree, os.environ["EDTSIM_GRID_CACHE"], ignore_errors=True)

REQUIRED_IN_CI = ("rclpy", "fmpy", "pythonfmu", "mcap", "rosbags")


def pytest_configure(config: pytest.Config) -> None:
    if os.environ.get("CI"):
        missing = [m for m in REQUIRED_IN_CI if importlib.util.find_spec(m) is None]
        if missing:
            raise pytest.UsageError(
                f"CI is set but {', '.join(missing)} cannot be imported: the ROS 2 / FMU tests must run in CI, "
                "install the project with `pip install -e '.[all]'` (the README's set-up does)."
            )


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if exitstatus == pytest.ExitCode.NO_TESTS_COLLECTED:
        session.exitstatus = pytest.ExitCode.USAGE_ERROR  # 'no tests' must never pass


@pytest.fixture(scope="session")
def fmu_cache(tmp_path_factory) -> Path:
    """The FMU build cache of the session, shared by the FMU test modules (the five FMUs are built once)."""
    return tmp_path_factory.getbasetemp() / "fmu-cache"


@pytest.fixture(scope="session")
def fmu_dir(fmu_cache) -> Path:
    """The directory of the five cached FMUs (built on first use; needs pythonfmu)."""
    from fmus.build import cached_fmus

    return next(iter(cached_fmus(cache_dir=fmu_cache).values())).parent
