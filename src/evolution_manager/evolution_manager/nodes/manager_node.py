"""evolution_manager node: evaluate genomes through ROS workers, and start / monitor / stop evolution runs.

Services (neatnav_interfaces/srv, typed: see the .srv files for every field and unit):
Nothing a caller sends is trusted (evaluation.requests; docs/interfaces.md, "Trust model"): genomes
come as text or JSON, or as paths under the `genome_root` parameter; runs go only under `runs_root`;
every number is bounded; an error never quotes a file.
- `~/evaluate` (Evaluate): the request's genomes on generation `generation` of the task
  (`experiment`, `seed`, `trials`, `time_limit_s`; 0 = the experiment's default), through `workers`
  sim_worker_node processes (node parameter; spawned here unless `spawn_workers` is false) -> `fitness`
  (one per genome, exactly the in-process evaluator's numbers) and `seconds`.
- `~/start_run` (StartRun): `neatnav evolve --out <runs_root>/<run_dir> <args...>` as a child process that
  dies with the node (for example
  args ["--experiment", "bearing", "--method", "neat-gru", "--seed", "1", "--backend", "ros"]);
- `~/run_status` (RunStatus): started, running, finished + returncode, run_dir, generations_logged;
- `~/stop_run` (StopRun): SIGINT to the run (it checkpoints and stops).
Failures answer `success = false` with a one-line `message`; the node keeps serving.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from footbot_sim.nodes import common
from rclpy.node import Node

from neatnav_interfaces.srv import Evaluate, RunStatus, StartRun, StopRun


class ManagerNode(Node):
    """Evaluate genomes through ROS workers; start, watch and stop evolution runs (services)."""

    def __init__(self) -> None:
        super().__init__("evolution_manager")
        self.declare_parameter("workers", 2)
        self.declare_parameter("spawn_workers", True)
        # Where callers may point: genome paths only under genome_root, runs only under runs_root
        # ("" = genome paths refused (send genome text) / start_run refused). See evaluation.requests.
        self.declare_parameter("genome_root", "")
        self.declare_parameter("runs_root", "")
        self.run: subprocess.Popen[bytes] | None = None
        self.run_dir = ""
        self.evaluator: Any = None
        self.create_service(Evaluate, "~/evaluate", self._on_evaluate)
        self.create_service(StartRun, "~/start_run", self._on_start)
        self.create_service(RunStatus, "~/run_status", self._on_status)
        self.create_service(StopRun, "~/stop_run", self._on_stop)
        self.get_logger().info("evolution manager ready")

    def _value(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _on_evaluate(self, request: Evaluate.Request, response: Evaluate.Response) -> Evaluate.Response:
        from evolution_manager.evaluation.requests import RequestError, check_evaluate
        from evolution_manager.evaluation.ros_backend import RosEvaluator
        from evolution_manager.experiment.tasks import make_task

        try:
            asked = check_evaluate(
                request.genomes,
                request.experiment,
                request.seed,
                request.generation,
                request.trials,
                request.time_limit_s,
                str(self._value("genome_root")),
            )
            task = make_task(
                asked.experiment, asked.seed, n_trials=asked.trials, time_limit_s=asked.time_limit_s
            )
            if self.evaluator is None:
                os.environ["NEATNAV_ROS_SPAWN_WORKERS"] = "1" if self._value("spawn_workers") else "0"
                self.evaluator = RosEvaluator(int(self._value("workers")))
            started = time.perf_counter()
            fitness = self.evaluator.evaluate(asked.genomes, task, asked.generation)
        except RequestError as exc:
            self.get_logger().warning(f"evaluate: refused: {exc}")
            response.success, response.message = False, str(exc)
            return response
        except Exception as exc:  # the node keeps serving whatever goes wrong; no detail reaches the peer
            self.get_logger().error(f"evaluate: {type(exc).__name__}: {exc}")
            response.success, response.message = False, f"evaluate failed ({type(exc).__name__})"
            return response
        response.success, response.message = True, f"{len(asked.genomes)} genomes evaluated"
        response.fitness = [float(f) for f in fitness]
        response.seconds = time.perf_counter() - started
        return response

    def _running(self) -> bool:
        return self.run is not None and self.run.poll() is None

    def _on_start(self, request: StartRun.Request, response: StartRun.Response) -> StartRun.Response:
        from evolution_manager.evaluation.requests import RequestError, check_start_run

        try:  # the request first: a bad one is refused (one line) whether or not a run is going
            run_dir, evolve_args = check_start_run(
                request.run_dir, request.args, str(self._value("runs_root"))
            )
        except RequestError as exc:
            self.get_logger().warning(f"start_run: refused: {exc}")
            response.success, response.message = False, str(exc)
            return response
        if self._running():
            response.success, response.message = False, "a run is already going"
            return response
        args = [sys.executable, "-m", "neatnav.cli", "evolve", "--out", str(run_dir), *evolve_args]
        # The run dies with this node, however the node dies (SIGKILL included): no orphan keeps writing.
        self.run = subprocess.Popen(args, preexec_fn=functools.partial(_die_with_node, os.getpid()))
        self.run_dir = str(run_dir)
        response.success, response.pid = True, self.run.pid
        response.message = " ".join(args)
        return response

    def _on_status(self, request: RunStatus.Request, response: RunStatus.Response) -> RunStatus.Response:
        table = Path(self.run_dir) / "generations.csv"
        response.started, response.running = self.run is not None, self._running()
        response.run_dir = self.run_dir
        response.finished = self.run is not None and not response.running
        response.returncode = int(self.run.returncode) if response.finished else 0  # type: ignore[union-attr]
        if self.run_dir and table.is_file():
            response.generations_logged = max(0, len(table.read_text().splitlines()) - 1)
        return response

    def _on_stop(self, request: StopRun.Request, response: StopRun.Response) -> StopRun.Response:
        if not self._running():
            response.success, response.message = False, "no run is going"
            return response
        assert self.run is not None
        self.run.send_signal(signal.SIGINT)
        response.success, response.pid, response.message = True, self.run.pid, "SIGINT sent"
        return response

    def close(self) -> None:
        """Close the evaluator and stop a run that is still going (SIGINT, then wait)."""
        if self.evaluator is not None:
            self.evaluator.close()
        if self._running():
            assert self.run is not None
            self.run.send_signal(signal.SIGINT)
            self.run.wait(timeout=30)


def _die_with_node(node_pid: int) -> None:
    """preexec_fn of the evolve child: SIGKILL when the node's (main, spinning) thread ends; exit at
    once if the node died before the request took effect."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != node_pid:
        os._exit(1)


PR_SET_PDEATHSIG = 1


def main(argv: list[str] | None = None) -> int:
    """The `manager_node` console script."""
    return common.run_node(ManagerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
