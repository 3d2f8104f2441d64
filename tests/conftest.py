"""Shared test fixtures.

Data from ../shared is required: a missing file fails the test loudly (it never skips), because CI always
has ../shared next to the clone.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("NEATNAV_SHARED", REPO.parent / "shared"))

# Anything that starts ROS in the tests stays on loopback.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
# ...and on UDP loopback, not Fast DDS's shared-memory transport: the tests SIGKILL nodes, and a node killed
# while it holds a lock inside a /dev/shm port segment leaves that port locked for good, so a later process
# that draws the same domain and port blocks forever. UDP keeps no state between processes.
os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"


def shared_path(*parts: str) -> Path:
    """Path into ../shared; fails (not skips) when it is missing."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.fail(f"required shared data is missing: {path} (tests read ../shared; it must be present)")
    return path


@pytest.fixture(scope="session")
def kim209_dir() -> Path:
    return shared_path("datasets", "kim209", "envs")


@pytest.fixture(scope="session")
def kim209_astar() -> list[float]:
    return [float(v) for v in shared_path("datasets", "kim209", "astar_lengths.txt").read_text().split()]


@pytest.fixture(scope="session")
def training_set_dir() -> Path:
    return shared_path("datasets", "training_set")


@pytest.fixture(scope="session")
def genomes_dir() -> Path:
    return shared_path("genomes")
