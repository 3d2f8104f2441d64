"""Shared test fixtures.

Data from ../shared is required: a missing file fails the test loudly (it never skips), because CI always
has ../shared next to the clone.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from fastdds_shm import remove_stale_fastdds_files
from footbot_sim.ros_config import apply_loopback_profile

REPO = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("NEATNAV_SHARED", REPO.parent / "shared"))

# Anything that starts ROS in the tests stays on loopback.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
apply_loopback_profile(os.environ)  # ... with every DDS socket on 127.0.0.1 (footbot_sim.ros_config)


@pytest.fixture(autouse=True)
def _no_stale_dds_shared_memory() -> None:
    """Before each test: Fast DDS shared-memory files of killed nodes go (they can hang DDS: fastdds_shm)."""
    remove_stale_fastdds_files()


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
