"""Evaluation work items: what the multi-process and ROS 2 backends send to their workers.

A work item is one JSON-able dict (lists, numbers, strings; no JSON text inside it): the task (its class
and fields), the trials, a slice of genomes and the simulation options. The reply is another dict with
the outcome arrays. The transport serialises each once (the process pool pickles it in memory, the ROS
backend sends it as one JSON message); floats survive both exactly, so a worker's results are
bit-identical to an in-process evaluation.

Trials travel as their recipe when they have one: a generation's trials are {"generation": g}, and the
worker rebuilds the same mazes from (seed, generation, trial) with the task (they are deterministic; the
A* lengths, needed only for scoring, are not recomputed there). Other trial sets (test sets, a toy task's)
travel inline, their environments in neatnav's environment JSON. Genomes travel in the column form of
`genome_columns` (a fraction of the row form's size and decoding time) and are validated once, when the
worker compiles them.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from evolution_manager.evaluation.genome_columns import genome_from_columns, genome_to_columns
from evolution_manager.experiment.bounds import (
    MAX_GENERATION,
    MAX_GENOMES,
    MAX_SEED,
    MAX_TIME_LIMIT_TICKS,
    MAX_TRIALS,
    check_int,
    check_number,
)
from evolution_manager.experiment.tasks import Outcomes, SimOptions, Task, TrialSet

WORK_FORMAT = "neatnav-eval-work"
REPLY_FORMAT = "neatnav-eval-reply"
MAX_RADIUS_M = 100.0  # a goal radius larger than any arena
MAX_WHEEL_LIMIT_CM_S = 1000.0  # a wheel clamp (the Foot-bot's is 34.35 cm/s; < 0 = none)
OUTCOME_FIELDS = ("success", "collided", "steps", "path_length_m", "final_distance_m")


def encode_trial_source(trials: TrialSet | int) -> dict[str, Any]:
    """How a worker gets the trials: a generation number -> {"generation": g} (the worker rebuilds them
    with the task); an explicit trial set -> {"inline": encoded trials}."""
    if isinstance(trials, int):
        return {"generation": int(trials)}
    return {"inline": encode_trials(trials)}


def work_item(
    task: Task, trial_source: Mapping[str, Any], genomes: Sequence[Any], options: SimOptions
) -> dict[str, Any]:
    """One work item from an already encoded trial source (encode it once, send it in every item)."""
    return {
        "format": WORK_FORMAT,
        "task_class": f"{type(task).__module__}:{type(task).__qualname__}",
        "task": asdict(task),
        "trials": trial_source,
        "genomes": [genome_to_columns(g) for g in genomes],
        "options": dict(options),
    }


def encode_work(
    task: Task,
    trials: TrialSet | int,
    genomes: Sequence[Any],
    *,
    success_radius_m: float | None = None,
    time_limit_ticks: int | None = None,
    record_trajectories: bool = False,
) -> dict[str, Any]:
    """The work item of `genomes` on `trials` (a trial set, or a generation number; see `work_item`)."""
    options: SimOptions = {
        "success_radius_m": success_radius_m,
        "time_limit_ticks": time_limit_ticks,
        "record_trajectories": bool(record_trajectories),
    }
    return work_item(task, encode_trial_source(trials), genomes, options)


def encode_trials(trials: TrialSet) -> dict[str, Any]:
    """An explicit trial set as JSON-able data (environments in neatnav's environment JSON)."""
    from footbot_sim.environment import environment_to_dict

    envs = [env if isinstance(env, dict) else environment_to_dict(env) for env in trials.environments]
    return {
        "environments": envs,
        "world_index": trials.world_index.tolist(),
        "start": trials.start.tolist(),
        "astar_m": [None if np.isnan(v) else float(v) for v in trials.astar_m],
    }


def decode_trials(data: Mapping[str, Any], *, raw_environments: bool = False) -> TrialSet:
    """The inverse of `encode_trials` (a toy task may keep plain dicts as environments)."""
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


def _task_class(name: str, trusted: bool = True) -> type[Task]:
    module_name, _, qualname = name.partition(":")
    if not trusted and not (
        module_name == "evolution_manager" or module_name.startswith("evolution_manager.")
    ):
        # A work item from the network never makes a worker import a module outside neatnav's tasks.
        raise ValueError(f"work item: field 'task_class' {name!r:.100} is not a neatnav Task")
    # Only task classes may be named: a work item never makes a worker import arbitrary code paths.
    cls = getattr(importlib.import_module(module_name), qualname, None)
    if not (isinstance(cls, type) and issubclass(cls, Task)):
        raise ValueError(f"work item: field 'task_class' {name!r} is not a neatnav Task")
    return cls


# The last trial source object seen, its task and its trials: a worker that is handed the same source object
# for several items (the Ray backend's batches of one generation) rebuilds or decodes the trials once.
_last_trials: list[tuple[Mapping[str, Any], Task, TrialSet]] = []


def _trials(task: Task, source: Mapping[str, Any]) -> TrialSet:
    if _last_trials and _last_trials[0][0] is source and _last_trials[0][1] == task:
        return _last_trials[0][2]
    if "generation" in source:
        trials = task.trials(int(source["generation"]), with_astar=False)
    else:
        trials = decode_trials(source["inline"], raw_environments=task.raw_environments)
    _last_trials[:] = [(source, task, trials)]
    return trials


def check_work_numbers(request: Mapping[str, Any]) -> None:
    """Every number of a work item within `experiment.bounds` (ValueError naming the field): a work
    item from a peer can neither overflow the engine (time limits of 1e300 ticks) nor feed it NaN."""
    task, options, trials = request["task"], request["options"], request["trials"]
    check_int("task.seed", task["seed"], 0, MAX_SEED)
    check_int("task.n_trials", task["n_trials"], 1, MAX_TRIALS)
    check_int("task.time_limit_ticks", task["time_limit_ticks"], 1, MAX_TIME_LIMIT_TICKS)
    check_number("task.success_radius_m", task.get("success_radius_m", 1.0), 0.0, MAX_RADIUS_M, low_open=True)
    if task.get("max_wheel_cm_s") is not None:
        check_number("task.max_wheel_cm_s", task["max_wheel_cm_s"], -1.0, MAX_WHEEL_LIMIT_CM_S)
    if options.get("time_limit_ticks") is not None:
        check_int("options.time_limit_ticks", options["time_limit_ticks"], 1, MAX_TIME_LIMIT_TICKS)
    if options.get("success_radius_m") is not None:
        check_number(
            "options.success_radius_m", options["success_radius_m"], 0.0, MAX_RADIUS_M, low_open=True
        )
    if "generation" in trials:
        check_int("trials.generation", trials["generation"], 0, MAX_GENERATION)
    if len(request["genomes"]) > MAX_GENOMES:
        raise ValueError(f"genomes: {len(request['genomes'])} genomes, at most {MAX_GENOMES} per work item")


def run_work(request: Mapping[str, Any], *, trusted: bool = True) -> dict[str, Any]:
    """Run one work item (in a worker process or a ROS worker node) and answer with the outcomes.

    `trusted=False` (a ROS worker: any peer may send work) also bounds every number
    (`check_work_numbers`) and names only neatnav's own task classes.
    """
    try:
        if request.get("format") != WORK_FORMAT:
            raise ValueError(f"field 'format' is not {WORK_FORMAT!r}")
        if not trusted:
            check_work_numbers(request)
        task = _task_class(str(request["task_class"]), trusted)(**request["task"])
        trials = _trials(task, request["trials"])
        # Structure only here: compiling the networks validates each genome (once).
        genomes = [
            genome_from_columns(g, source="work item genome", validate=False) for g in request["genomes"]
        ]
        options = request["options"]
        success_radius_m, time_limit_ticks = options["success_radius_m"], options["time_limit_ticks"]
        record = bool(options["record_trajectories"])
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"work item: malformed request ({type(exc).__name__}: {exc})") from None
    outcomes = task.simulate(
        genomes,
        trials,
        success_radius_m=success_radius_m,
        time_limit_ticks=time_limit_ticks,
        record_trajectories=record,
    )
    return encode_outcomes(outcomes)


def encode_outcomes(outcomes: Outcomes) -> dict[str, Any]:
    """The reply of a work item: the outcome arrays as lists (JSON-able)."""
    payload: dict[str, Any] = {"format": REPLY_FORMAT}
    payload.update({name: getattr(outcomes, name).tolist() for name in OUTCOME_FIELDS})
    payload["n_trials"] = int(outcomes.success.shape[1]) if outcomes.success.ndim == 2 else 0
    if outcomes.trajectories is not None:
        payload["trajectories"] = [[t.tolist() for t in row] for row in outcomes.trajectories]
    return payload


def decode_outcomes(reply: Mapping[str, Any]) -> Outcomes:
    """The inverse of `encode_outcomes` (ValueError naming the problem on a malformed reply)."""
    try:
        if reply.get("format") != REPLY_FORMAT:
            raise ValueError(f"field 'format' is not {REPLY_FORMAT!r}")
        shape = (-1, int(reply["n_trials"]))
        trajectories = None
        if "trajectories" in reply:
            trajectories = [
                [np.array(t, dtype=np.float64).reshape(-1, 2) for t in row] for row in reply["trajectories"]
            ]
        return Outcomes(
            success=np.array(reply["success"], dtype=bool).reshape(shape),
            collided=np.array(reply["collided"], dtype=bool).reshape(shape),
            steps=np.array(reply["steps"], dtype=np.int32).reshape(shape),
            path_length_m=np.array(reply["path_length_m"], dtype=np.float64).reshape(shape),
            final_distance_m=np.array(reply["final_distance_m"], dtype=np.float64).reshape(shape),
            trajectories=trajectories,
        )
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"work reply: malformed ({type(exc).__name__}: {exc})") from None
