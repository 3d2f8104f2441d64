"""The ROS backend: a manager dispatching JSON batches to sim_worker_node processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.ros.protocol import BatchScheduler
from rosutil import domain_id, ros_env, stop_nodes


def test_scheduler_times_out_and_redispatches_to_a_live_worker() -> None:
    s = BatchScheduler(n_batches=3, batch_timeout_s=10.0, heartbeat_timeout_s=1.0)
    for w in ("a", "b"):
        s.heartbeat(w, 0.0)
    first = dict(s.assign(0.0))
    assert sorted(first.values()) == ["a", "b"] and len(first) == 2
    s.heartbeat("a", 0.9)
    # b stops beating: its batch comes back and goes to a once a is idle again.
    taken = s.expire(1.5)
    assert [(worker, reason.startswith("worker stopped")) for _, worker, reason in taken] == [("b", True)]
    batch_a = next(b for b, w in first.items() if w == "a")
    assert s.result(batch_a, "reply-a") and not s.result(batch_a, "late copy")
    again = s.assign(1.5)
    assert len(again) == 1 and again[0][1] == "a"
    # a worker past the deadline is taken off and not trusted again in this run
    s.heartbeat("a", 12.0)
    assert [w for _, w, _ in s.expire(12.0)] == ["a"] and s.alive(12.0) == []
    assert s.redispatched == 2 and not s.finished


def _requests(genomes_dir: Path, n_batches: int) -> list[dict]:
    from evolution_manager.evaluation.work import encode_work
    from evolution_manager.experiment.tasks import make_task
    from neatgru_controller.formats import load_genome

    task = make_task("bearing", seed=3, n_trials=2, time_limit_s=15.0)
    trials = task.trials(0)
    genomes = [load_genome(genomes_dir / "bearing_neat_gru" / f"g{k}") for k in range(1, 5)]
    size = len(genomes) // n_batches
    return [encode_work(task, trials, genomes[i * size : (i + 1) * size]) for i in range(n_batches)]


def _start_worker(name: str, domain: int) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "evolution_manager.nodes.sim_worker_node",
            "--ros-args",
            "-p",
            f"worker_name:={name}",
            "-p",
            "heartbeat_s:=0.2",
        ],
        env=ros_env(domain),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.mark.ros
def test_manager_detects_a_dead_worker_and_redispatches(
    genomes_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from evolution_manager.evaluation.work import run_work
    from evolution_manager.ros.evaluation_client import RosEvaluationClient

    domain = domain_id()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    requests = _requests(genomes_dir, 2)
    expected = [run_work(r) for r in requests]
    workers = [_start_worker("alive", domain), _start_worker("doomed", domain)]
    client = RosEvaluationClient(workers=2, spawn=False, heartbeat_timeout_s=1.0, batch_timeout_s=60.0)
    try:
        assert client.wait_for_workers(2, timeout_s=30.0) == ["alive", "doomed"]
        os.kill(workers[1].pid, signal.SIGSTOP)  # frozen: no more heartbeats, never replies
        replies = client.run(requests)
    finally:
        client.close()
        for process in workers:
            process.kill()
            process.wait()
    assert replies == expected  # the batch of the dead worker was run again by the live one
    assert any("taken back from doomed" in line for line in client.log)


@pytest.mark.ros
def test_ros_backend_evaluates_like_in_process(genomes_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from evolution_manager.evaluation.evaluator import make_evaluator
    from evolution_manager.experiment.tasks import make_task
    from neatgru_controller.formats import load_genome

    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id()))
    task = make_task("bearing", seed=5, n_trials=2, time_limit_s=15.0)
    genomes = [load_genome(genomes_dir / "bearing_neat_gru" / f"g{k}") for k in range(1, 4)]
    with make_evaluator("ros", workers=2) as ros:  # spawns two local sim_worker_node processes
        got = ros.evaluate(genomes, task, generation=1)
    np.testing.assert_array_equal(got, make_evaluator("inprocess").evaluate(genomes, task, generation=1))


@pytest.mark.ros
def test_manager_node_typed_services(genomes_dir: Path, tmp_path: Path) -> None:
    """neatnav_interfaces/srv/Evaluate gives exactly the in-process fitness; the run services answer."""
    import rclpy
    from evolution_manager.evaluation.evaluator import make_evaluator
    from evolution_manager.experiment.tasks import make_task
    from neatgru_controller.formats import load_genome
    from rosutil import call

    from neatnav_interfaces.srv import Evaluate, RunStatus, StopRun

    domain = domain_id()
    paths = [str(genomes_dir / "bearing_neat_gru" / f"g{k}") for k in (1, 2)]
    log = tmp_path / "manager.log"
    manager = subprocess.Popen(
        [sys.executable, "-m", "evolution_manager.nodes.manager_node", "--ros-args", "-p", "workers:=1"]
        + ["-p", f"genome_root:={genomes_dir}"],  # genome paths only under it (issue 24)
        env=ros_env(domain),
        stdout=log.open("wb"),
        stderr=subprocess.STDOUT,
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("manager_probe")
    try:
        evaluate = node.create_client(Evaluate, "/evolution_manager/evaluate")
        request = Evaluate.Request(
            genomes=paths, experiment="bearing", seed=2, generation=3, trials=1, time_limit_s=10.0
        )
        answer = call(node, evaluate, request, timeout_s=90.0)
        assert answer.success, log.read_text()  # type: ignore[attr-defined]
        got = list(answer.fitness)  # type: ignore[attr-defined]
        missing = call(node, evaluate, Evaluate.Request(genomes=[str(tmp_path / "nope")]))
        assert not missing.success and "nope" in missing.message  # type: ignore[attr-defined]
        run_status = node.create_client(RunStatus, "/evolution_manager/run_status")
        status = call(node, run_status, RunStatus.Request())
        assert not status.started and not status.running  # type: ignore[attr-defined]
        stop = call(node, node.create_client(StopRun, "/evolution_manager/stop_run"), StopRun.Request())
        assert not stop.success and stop.message == "no run is going"  # type: ignore[attr-defined]
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_nodes(manager, timeout_s=30.0) == [0]
    task = make_task("bearing", seed=2, n_trials=1, time_limit_s=10.0)
    expected = make_evaluator("inprocess").evaluate([load_genome(p) for p in paths], task, generation=3)
    np.testing.assert_array_equal(got, expected)
