"""Evaluation work as JSON text: what the multi-process and ROS 2 backends send to their workers.

A request holds the task, the trial set (environments in neatnav's environment JSON, encoded once per
trial set) and a slice of genomes (the column form of `genome_columns`: a fraction of the row form's size
and decoding time, a population per message);
the reply holds the outcome arrays. JSON floats round-trip exactly, so a worker's results are
bit-identical to an in-process evaluation. A ROS worker node only has to call
`run_work_json(request) -> reply` on the text it receives.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from typing import Any

import numpy as np

from evolution_manager.evaluation.genome_columns import genome_from_columns, genome_to_columns
from evolution_manager.experiment.tasks import Outcomes, Task, TrialSet

WORK_FORMAT = "neatnav-eval-work"
REPLY_FORMAT = "neatnav-eval-reply"


def encode_work(
    task: Any,
    trials: TrialSet,
    genomes: list[Any],
    *,
    success_radius_m: float | None = None,
    time_limit_ticks: int | None = None,
    record_trajectories: bool = False,
) -> str:
    head = json.dumps(
        {
            "format": WORK_FORMAT,
            "task_class": f"{type(task).__module__}:{type(task).__qualname__}",
            "task": asdict(task),
            "genomes": [genome_to_columns(g) for g in genomes],
            "success_radius_m": success_radius_m,
            "time_limit_ticks": time_limit_ticks,
            "record_trajectories": bool(record_trajectories),
        }
    )
    return f'{head[:-1]}, "trials": {_trials_json(trials)}}}'  # head is an object: splice one more field in


# The trial set's JSON, kept for the last trial set seen: a generation sends the same trials in every work
# item (one per worker), and environments are the dear part to encode.
_last_trials: list[tuple[TrialSet, str]] = []


def _trials_json(trials: TrialSet) -> str:
    if _last_trials and _last_trials[0][0] is trials:
        return _last_trials[0][1]
    text = json.dumps(encode_trials(trials))
    _last_trials[:] = [(trials, text)]
    return text


def encode_trials(trials: TrialSet) -> dict[str, Any]:
    from footbot_sim.environment import environment_to_dict

    envs = [env if isinstance(env, dict) else environment_to_dict(env) for env in trials.environments]
    return {
        "environments": envs,
        "world_index": trials.world_index.tolist(),
        "start": trials.start.tolist(),
        "astar_m": [None if np.isnan(v) else float(v) for v in trials.astar_m],
    }


def decode_trials(data: dict[str, Any], *, raw_environments: bool = False) -> TrialSet:
    if raw_environments:
        envs = list(data["environments"])
    else:
        from footbot_sim.environment import environment_from_dict

        envs = [
            environment_from_dict(e, source=f"work item environment {i}", validate=False)
            for i, e in enumerate(data["environments"])
        ]
    return TrialSet(
        environments=envs,
        world_index=np.array(data["world_index"], dtype=np.int32),
        start=np.array(data["start"], dtype=np.float64).reshape(-1, 3),
        astar_m=np.array([np.nan if v is None else v for v in data["astar_m"]], dtype=np.float64),
    )


def _task_class(name: str) -> type:
    import importlib

    module_name, _, qualname = name.partition(":")
    # Only task classes may be named: a work item never makes a worker import arbitrary code paths.
    cls = getattr(importlib.import_module(module_name), qualname, None)
    if not (isinstance(cls, type) and issubclass(cls, Task)):
        raise ValueError(f"work item: field 'task_class' {name!r} is not a neatnav Task")
    return cls


def run_work_json(request: str) -> str:
    """Run one work item (in a worker process or a ROS worker node) and answer with the outcomes."""
    try:
        data = json.loads(request)
        if data.get("format") != WORK_FORMAT:
            raise ValueError(f"field 'format' is not {WORK_FORMAT!r}")
        task = _task_class(data["task_class"])(**data["task"])
        trials = decode_trials(data["trials"], raw_environments=task.raw_environments)
        genomes = [genome_from_columns(g, source="work item genome") for g in data["genomes"]]
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise ValueError(f"work item: malformed request ({type(exc).__name__}: {exc})") from None
    outcomes = task.simulate(
        genomes,
        trials,
        success_radius_m=data["success_radius_m"],
        time_limit_ticks=data.get("time_limit_ticks"),
        record_trajectories=data["record_trajectories"],
    )
    return encode_outcomes(outcomes)


def encode_outcomes(outcomes: Outcomes) -> str:
    payload: dict[str, Any] = {
        "format": REPLY_FORMAT,
        "success": outcomes.success.tolist(),
        "collided": outcomes.collided.tolist(),
        "steps": outcomes.steps.tolist(),
        "path_length_m": outcomes.path_length_m.tolist(),
        "final_distance_m": outcomes.final_distance_m.tolist(),
        "n_trials": int(outcomes.success.shape[1]) if outcomes.success.ndim == 2 else 0,
    }
    if outcomes.trajectories is not None:
        payload["trajectories"] = [[t.tolist() for t in row] for row in outcomes.trajectories]
    return json.dumps(payload)


def decode_outcomes(reply: str) -> Outcomes:
    try:
        data = json.loads(reply)
        if data.get("format") != REPLY_FORMAT:
            raise ValueError(f"field 'format' is not {REPLY_FORMAT!r}")
        shape = (-1, int(data["n_trials"]))
        trajectories = None
        if "trajectories" in data:
            trajectories = [
                [np.array(t, dtype=np.float64).reshape(-1, 2) for t in row] for row in data["trajectories"]
            ]
        return Outcomes(
            success=np.array(data["success"], dtype=bool).reshape(shape),
            collided=np.array(data["collided"], dtype=bool).reshape(shape),
            steps=np.array(data["steps"], dtype=np.int32).reshape(shape),
            path_length_m=np.array(data["path_length_m"], dtype=np.float64).reshape(shape),
            final_distance_m=np.array(data["final_distance_m"], dtype=np.float64).reshape(shape),
            trajectories=trajectories,
        )
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise ValueError(f"work reply: malformed ({type(exc).__name__}: {exc})") from None
