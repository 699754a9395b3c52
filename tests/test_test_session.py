"""The test session's own set-up (tests/conftest.py): a ROS_DOMAIN_ID no other session holds."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def test_a_second_session_claims_another_domain_id():
    """Two sessions at once (here: this one and a child that loads the same set-up) never share
    a ROS_DOMAIN_ID, whatever their pids: this session's id is locked while it runs."""
    mine = os.environ["ROS_DOMAIN_ID"]
    env = {k: v for k, v in os.environ.items() if k not in ("EDTSIM_TEST_DOMAIN_ID", "ROS_DOMAIN_ID")}
    # the child starts its search where this session started (the same pid): the lock must send it on
    code = f"import os; os.getpid = lambda: {os.getpid()}; import tests.conftest; print(os.environ['ROS_DOMAIN_ID'])"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, check=True)
    theirs = out.stdout.strip()
    assert theirs != mine and 1 <= int(theirs) <= 101
