"""evolution_manager node: evaluate genomes through ROS workers, and start / monitor / stop evolution runs.

Services (std_srvs/Trigger; inputs are parameters, the answer is JSON in `message`):
- `~/evaluate`: the genome files in `genomes` (string array) on generation `generation` of the task
  (`experiment`, `seed`, `trials`, `time_limit_s`), through `workers` sim_worker_node processes (spawned
  here unless `spawn_workers` is false) -> {"fitness": [...], "seconds": s}.
- `~/start_run`: `neatnav evolve --out <run_dir> <run_args>` as a child process (for example
  run_args "--experiment bearing --method neat-gru --seed 1 --backend ros --workers 2");
- `~/run_status`: {"running", "returncode", "run_dir", "generations_logged"};
- `~/stop_run`: SIGINT to the run (it checkpoints and stops).
"""

from __future__ import annotations

import json
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from footbot_sim.nodes import common
from rclpy.node import Node
from std_srvs.srv import Trigger


class ManagerNode(Node):
    def __init__(self) -> None:
        super().__init__("evolution_manager")
        declare = self.declare_parameter
        declare("workers", 2)
        declare("spawn_workers", True)
        declare("experiment", "bearing")
        declare("seed", 0)
        declare("trials", 0)            # 0 = the experiment's default
        declare("time_limit_s", 0.0)    # 0 = the experiment's default
        declare("generation", 0)
        declare("genomes", [""])
        declare("run_dir", "")
        declare("run_args", "")
        self.run: subprocess.Popen[bytes] | None = None
        self.evaluator: Any = None
        for name, handler in (("evaluate", self._on_evaluate), ("start_run", self._on_start),
                              ("run_status", self._on_status), ("stop_run", self._on_stop)):
            self.create_service(Trigger, f"~/{name}", handler)
        self.get_logger().info("evolution manager ready")

    def _value(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _answer(self, response: Trigger.Response, ok: bool, payload: dict[str, Any]) -> Trigger.Response:
        response.success, response.message = ok, json.dumps(payload)
        return response

    def _on_evaluate(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        from neatgru_controller.formats import load_genome

        from evolution_manager.evaluation.evaluator import RosEvaluator
        from evolution_manager.experiment.tasks import make_task

        try:
            paths = [p for p in self._value("genomes") if p]
            if not paths:
                raise ValueError("parameter 'genomes': no genome files given")
            genomes = [load_genome(p) for p in paths]
            trials, limit = int(self._value("trials")), float(self._value("time_limit_s"))
            task = make_task(str(self._value("experiment")), int(self._value("seed")),
                             n_trials=trials or None, time_limit_s=limit or None)
            if self.evaluator is None:
                import os

                os.environ["NEATNAV_ROS_SPAWN_WORKERS"] = "1" if self._value("spawn_workers") else "0"
                self.evaluator = RosEvaluator(int(self._value("workers")))
            started = time.perf_counter()
            fitness = self.evaluator.evaluate(genomes, task, int(self._value("generation")))
        except (ValueError, FileNotFoundError, OSError) as exc:
            self.get_logger().warning(f"evaluate: {exc}")
            return self._answer(response, False, {"error": str(exc)})
        return self._answer(response, True, {"fitness": [float(f) for f in fitness], "genomes": paths,
                                             "seconds": round(time.perf_counter() - started, 3)})

    def _on_start(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.run is not None and self.run.poll() is None:
            return self._answer(response, False, {"error": "a run is already going"})
        run_dir = str(self._value("run_dir"))
        if not run_dir:
            return self._answer(response, False, {"error": "parameter 'run_dir' is empty"})
        args = [sys.executable, "-m", "neatnav.cli", "evolve", "--out", run_dir,
                *shlex.split(str(self._value("run_args")))]
        self.run = subprocess.Popen(args)
        return self._answer(response, True, {"pid": self.run.pid, "command": args})

    def _on_status(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        run_dir = Path(str(self._value("run_dir")))
        table = run_dir / "generations.csv"
        logged = max(0, len(table.read_text().splitlines()) - 1) if table.is_file() else 0
        running = self.run is not None and self.run.poll() is None
        code = None if self.run is None or running else self.run.returncode
        return self._answer(response, True, {"running": running, "returncode": code, "run_dir": str(run_dir),
                                             "generations_logged": logged})

    def _on_stop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.run is None or self.run.poll() is not None:
            return self._answer(response, False, {"error": "no run is going"})
        self.run.send_signal(signal.SIGINT)
        return self._answer(response, True, {"stopping": self.run.pid})

    def close(self) -> None:
        if self.evaluator is not None:
            self.evaluator.close()
        if self.run is not None and self.run.poll() is None:
            self.run.send_signal(signal.SIGINT)
            self.run.wait(timeout=30)


def main(argv: list[str] | None = None) -> int:
    return common.run_node(ManagerNode, argv)


if __name__ == "__main__":
    raise SystemExit(main())
