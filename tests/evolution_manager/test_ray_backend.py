"""The Ray backends: bit-identical fitness, lost workers, bad addresses, a killed and resumed Ray campaign.

One local Ray of 2 CPUs for the module (loopback only, no dashboard, no usage stats), shut down at the end;
no process of it may outlive the module.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from evolution_manager.evaluation import ray_cluster
from evolution_manager.evaluation.evaluator import make_evaluator
from evolution_manager.evaluation.ray_evaluator import BATCHES_PER_WORKER
from evolution_manager.experiment.tasks import TEST_RADIUS_M, load_test_set, make_task
from evolution_manager.run.campaign import make_spec, run_campaign
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS
from neatgru_controller.config import PRESETS
from neatgru_controller.episodes import EPISODE_PATH_ENV
from neatgru_controller.population import Population, start_genome

START_LIMIT_S = 90.0  # a cold local Ray on a loaded 2-core machine: ~5-15 s


def _neatnav(*args: str) -> list[str]:
    return [sys.executable, "-c", "import sys; from neatnav.cli import main; sys.exit(main())", *args]


def _processes(marker: str, raylets: list[int]) -> dict[int, str]:
    """A local Ray's processes now, its agents included (children of its raylets): PID -> start time."""
    known = {pid: "" for pid in ray_cluster.session_processes(marker)}  # found by their marker
    known.update(ray_cluster.children(raylets))
    return known


def _wait_gone(marker: str, known: dict[int, str], timeout_s: float = 20.0) -> list[int]:
    """Processes of a local Ray (with `marker`, or noted in `known`) still alive after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    agents = {pid: started for pid, started in known.items() if started}  # the raylets' children
    while time.monotonic() < deadline:
        left = set(ray_cluster.session_processes(marker)) | set(ray_cluster.still_alive(agents))
        if not left:
            break
        time.sleep(0.2)
    return sorted(left)


@pytest.fixture(scope="module")
def local_ray() -> Iterator[str]:
    started = time.monotonic()
    assert ray_cluster.connect(num_cpus=2)
    assert time.monotonic() - started < START_LIMIT_S
    session = ray_cluster.local_session()
    assert session is not None and session[1], "no raylet found for the local Ray"
    yield session[0]
    known = _processes(*session)
    # Guard against a vacuous check below. The raylet's agents are usually found only as its children, but
    # some start with the session marker too, so only "some process of this Ray was found" is certain.
    assert known, "found no process of the module's local Ray"
    ray_cluster.shutdown()
    assert _wait_gone(session[0], known) == [], "processes of the module's local Ray outlived its shutdown"


def _listening(pids: list[int]) -> list[str]:
    """Local addresses of the TCP listening and bound UDP sockets that `pids` hold."""
    inodes: set[str] = set()
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
                if link.startswith("socket:["):
                    inodes.add(link[8:-1])
        except OSError:
            continue
    found = []
    for table, wanted in (("tcp", "0A"), ("tcp6", "0A"), ("udp", "07"), ("udp6", "07")):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == wanted and fields[9] in inodes:
                found.append(f"{table} {fields[1]}")
    return found


def _loopback(entry: str) -> bool:
    table, address = entry.split()
    host = address.split(":")[0]
    if table.endswith("6"):  # ::1, or ::ffff:127.x.y.z (words in host byte order)
        return host == "00000000000000000000000001000000" or (
            host[:24] == "0000000000000000FFFF0000" and host[-2:] == "7F"
        )
    return host[-2:] == "7F"  # 127.x.y.z, little-endian hex


def test_local_ray_listens_on_loopback_only_and_ray_loads_lazily(local_ray: str) -> None:
    session = ray_cluster.local_session()
    assert session is not None
    sockets = _listening(list(_processes(*session)))  # the raylet's agents included
    assert sockets, "found no socket of the local Ray (the check would pass vacuously)"
    assert [s for s in sockets if not _loopback(s)] == []
    # token authentication with a per-session token in the environment (none written to ~/.ray)
    assert os.environ.get("RAY_AUTH_MODE") == "token" and len(os.environ.get("RAY_AUTH_TOKEN", "")) == 64
    code = (
        "import sys, neatnav.cli, evolution_manager.evaluation.evaluator, evolution_manager.run.campaign\n"
        "assert 'ray' not in sys.modules, 'ray imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def _bearing(n_genomes: int, seed: int, time_limit_s: float, trials: int = 2) -> tuple[Any, list[Any]]:
    task = make_task("bearing", seed, n_trials=trials, time_limit_s=time_limit_s)
    genomes = Population(PRESETS["ap_35"].replace(pop_size=n_genomes), seed, start=start_genome(15, 2)).ask()
    return task, genomes


def _assert_same_outcomes(got: Any, expected: Any) -> None:
    for name in ("success", "collided", "steps", "path_length_m", "final_distance_m"):
        np.testing.assert_array_equal(getattr(got, name), getattr(expected, name), err_msg=name)


def test_fitness_is_bit_identical_to_inprocess(local_ray: str, kim209_dir: Path) -> None:
    # 160 robots: the in-process batch runs numba's threaded kernels, each Ray batch (40) the serial ones.
    task, genomes = _bearing(40, 5, 20.0, trials=4)
    inprocess = make_evaluator("inprocess")
    expected = inprocess.evaluate(genomes, task, generation=3)
    with make_evaluator("ray", 2) as ray:
        got = ray.evaluate(genomes, task, generation=3)
        # More batches than workers: a slow worker does not hold the rest up.
        assert len(ray.batch_seconds) == 2 * BATCHES_PER_WORKER > 2
        np.testing.assert_array_equal(got.fitness, expected.fitness)
        np.testing.assert_array_equal(got.per_trial, expected.per_trial)
        _assert_same_outcomes(got.outcomes, expected.outcomes)
        assert np.unique(got.outcomes.final_distance_m).size > 1  # not trivially equal
        # A test-set evaluation: inline trials (209-env sets travel this way) and the option overrides.
        test_set = load_test_set(kim209_dir, 3)
        options = {"success_radius_m": TEST_RADIUS_M, "time_limit_ticks": 200}
        expected_test = inprocess.run(genomes[:3], task, test_set, **options)
        _assert_same_outcomes(ray.run(genomes[:3], task, test_set, **options), expected_test)


def test_ray_and_processes_on_the_episode_kernel_match_the_per_tick_path(
    local_ray: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The workers run the whole-episode kernel (the default); the reference is the per-tick path in-process.
    task, genomes = _bearing(12, 9, 30.0, trials=3)
    monkeypatch.setenv(EPISODE_PATH_ENV, "per-tick")
    expected = make_evaluator("inprocess").evaluate(genomes, task, generation=4)
    monkeypatch.setenv(EPISODE_PATH_ENV, "episode")
    for backend in ("processes", "ray"):
        with make_evaluator(backend, 2) as evaluator:
            got = evaluator.evaluate(genomes, task, generation=4)
        np.testing.assert_array_equal(got.fitness, expected.fitness, err_msg=backend)
        _assert_same_outcomes(got.outcomes, expected.outcomes)
    assert np.unique(expected.outcomes.path_length_m).size > 1  # not trivially equal


def _batch_workers(marker: str) -> list[int]:
    """Ray workers of this module's Ray that are running an evaluation batch now."""
    busy = []
    for pid in ray_cluster.session_processes(marker):
        try:
            if Path(f"/proc/{pid}/cmdline").read_bytes().startswith(b"ray::run_batch"):
                busy.append(pid)
        except OSError:
            pass
    return busy


def test_a_worker_killed_mid_batch_is_retried_with_a_warning(
    local_ray: str, caplog: pytest.LogCaptureFixture
) -> None:
    task, genomes = _bearing(8, 6, 60.0)
    expected = make_evaluator("inprocess").evaluate(genomes, task, generation=2)
    killed: list[int] = []

    def kill_one() -> None:
        deadline = time.monotonic() + 60
        while not killed and time.monotonic() < deadline:
            for pid in _batch_workers(local_ray)[:1]:
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.005)

    killer = threading.Thread(target=kill_one)
    with make_evaluator("ray", 2) as ray, caplog.at_level("WARNING", logger="neatnav.ray"):
        killer.start()
        got = ray.evaluate(genomes, task, generation=2)
        killer.join()
    assert killed, "no batch was seen running: nothing was killed"
    np.testing.assert_array_equal(got, expected)
    warnings = [r.getMessage() for r in caplog.records]
    assert any("lost its worker" in w and "resubmitted" in w for w in warnings), warnings


def test_bad_addresses_and_version_mismatch_are_one_line_errors(local_ray: str, tmp_path: Path) -> None:
    out = tmp_path / "run"
    tiny = [
        "--experiment",
        "bearing",
        "--method",
        "neat",
        "--seed",
        "1",
        "--generations",
        "1",
        "--out",
        str(out),
    ]
    started = time.monotonic()
    result = subprocess.run(
        _neatnav("evolve", *tiny, "--backend", "ray", "--ray-address", "127.0.0.1:1"),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert time.monotonic() - started < 30
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "no Ray cluster reachable" in result.stderr and not out.exists()
    # Something accepts TCP there but never answers: the deadline (here 3 s), then one line.
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        code = (
            "import sys; from evolution_manager.evaluation.ray_cluster import connect\n"
            f"try: connect('127.0.0.1:{silent.getsockname()[1]}', timeout_s=3)\n"
            "except ValueError as e: print(e, file=sys.stderr); sys.exit(2)"
        )
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    # A driver of another Ray version joining this module's cluster: Ray's own message, as one line.
    gcs = ray_cluster.ray_module().get_runtime_context().gcs_address
    code = "import sys, ray; ray.__version__ = '2.0.0'; from neatnav.cli import main; sys.exit(main())"
    result = subprocess.run(
        [sys.executable, "-c", code, "evolve", *tiny, "--backend", "ray", "--ray-address", gcs],
        capture_output=True,
        text=True,
        timeout=90,
    )
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "Version mismatch" in result.stderr and "Ray: 2.0.0" in result.stderr and not out.exists()


def _ray_started_by(pid: int) -> str | None:
    """The session marker of the local Ray that process `pid` started (its GCS is a child of it)."""
    for child in ray_cluster.session_processes():
        try:
            if int(Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                environ = Path(f"/proc/{child}/environ").read_bytes().split(b"\0")
                return next(e.split(b"=", 1)[1].decode() for e in environ if e.startswith(b"NEATNAV_RAY"))
        except (OSError, StopIteration):
            continue
    return None


CAMPAIGN = dict(generations=5, population=8, time_limit_s=10.0, checkpoint_every=1, test_envs="none")


def _final_files(campaign: Path) -> dict[str, Any]:
    """What must not depend on how the campaign ran: every file but timings, the MCAP log and the lock."""
    files: dict[str, Any] = {}
    for path in sorted(p for p in campaign.rglob("*") if p.is_file()):
        name = path.relative_to(campaign).as_posix()
        if path.name == "generations.csv":
            files[name] = [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(path)]
        elif path.suffix == ".json" and "checkpoints" in path.parts:
            state = json.loads(path.read_text())
            del state["state"]["loop"]["elapsed_s"]  # wall time since the run began
            files[name] = state
        elif path.name not in ("runlog.mcap", ".lock"):  # wall-clock log times; the writer's pid
            files[name] = path.read_bytes()
    return files


def test_ray_campaign_killed_and_resumed_equals_uninterrupted(local_ray: str, tmp_path: Path) -> None:
    """2 runs x 2 methods x 5 generations on a local Ray, SIGKILLed mid-way, resumed: same final files."""
    spec = make_spec("no-bearing", ["neat", "neat-gru"], 2, 1, **CAMPAIGN)
    reference = tmp_path / "reference"
    status = run_campaign(spec, reference, jobs=2, progress=open(os.devnull, "w"))  # noqa: SIM115
    assert set(status.values()) == {"finished"}
    killed = tmp_path / "killed"
    args = [
        "campaign",
        "--experiment",
        "no-bearing",
        "--runs",
        "2",
        "--generations",
        "5",
        "--population",
        "8",
        "--time-limit-s",
        "10",
        "--checkpoint-every",
        "1",
        "--test-envs",
        "none",
        "--out",
        str(killed),
        "--backend",
        "ray",
        "--jobs",
        "2",
    ]
    child = subprocess.Popen(_neatnav(*args), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + START_LIMIT_S
    while time.monotonic() < deadline and not list(killed.glob("*/seed_*/checkpoints/gen_000002.json")):
        time.sleep(0.01)
    marker = _ray_started_by(child.pid)
    assert marker is not None, "the killed driver had started no local Ray"
    known = _processes(marker, ray_cluster.raylets_of(marker))
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    runs = [killed / method / f"seed_{seed:03d}" for method in ("neat", "neat-gru") for seed in (1, 2)]
    resumable = [d for d in runs if (d / "config.toml").exists() and not (d / "DONE").exists()]
    assert resumable, "no run was killed between its first checkpoint and its end"
    assert _wait_gone(marker, known) == [], "processes of the killed driver's Ray survived it"
    # Started again, joining a running Ray (this module's) as a driver on a cluster's node does.
    gcs = ray_cluster.ray_module().get_runtime_context().gcs_address
    resumed = subprocess.run(
        _neatnav(*args, "--ray-address", gcs), capture_output=True, text=True, timeout=300
    )
    assert resumed.returncode == 0, resumed.stderr
    assert "resumed and finished" in resumed.stderr
    assert _final_files(killed) == _final_files(reference)
