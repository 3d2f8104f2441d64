"""The shared experiment files: one result set written from an experiment's outcomes, and read back.

I-Bug, the bug zoo and genome evaluation all write their results through `write_experiment_files`
(`write_experiment_run` for a footbot_sim.experiment.ExperimentRun; a batch of several genomes writes
one slice per genome), so that their files compare line by line:

- `summary.json`: n, success_rate (0..1), traj_astar_mean / _median (over all environments, failures
  included), the same over successes only, quartiles, counts, label, wall_s, parameters;
- `per_env.csv`: env,success,steps,path_m,astar_m,ratio,collided (one row per environment, input order);
- `trajectories/<env>.csv` (footbot_sim.trajectory format) and `grid.png` (renders, failures marked).

One of footbot_sim's I/O modules (with environment_io, trajectory and render): the format sits on the
ground floor because both ibug_controller and evolution_manager write it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from footbot_sim.experiment import ASTAR_GIVEN, maze_set, summarize

if TYPE_CHECKING:
    from footbot_sim.experiment import ExperimentRun

PER_ENV_COLUMNS = ("env", "success", "steps", "path_m", "astar_m", "ratio", "collided")


def _safe_name(name: str, index: int, seen: set[str]) -> str:
    """A file name for the environment's trajectory: its name, made unique and free of path characters."""
    base = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or f"env_{index}"
    candidate = base
    while candidate in seen:
        candidate = f"{base}_{index}"
        index += 1
    seen.add(candidate)
    return candidate


def _jsonable(value: Any) -> Any:
    if is_dataclass(value) and not isinstance(value, type):
        return {k: _jsonable(v) for k, v in asdict(value).items()}
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float | int | str | bool) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def nan_to_null(value: Any) -> Any:
    """A JSON tree with every NaN or infinite float replaced by None (written as null)."""
    if isinstance(value, dict):
        return {k: nan_to_null(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [nan_to_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_per_env_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write `per_env.csv`: PER_ENV_COLUMNS, one row per environment (flags as 0/1, floats to 6 decimals)."""
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(PER_ENV_COLUMNS)
        for row in rows:
            writer.writerow(
                [
                    row["env"],
                    int(row["success"]),
                    int(row["steps"]),
                    f"{row['path_m']:.6f}",
                    f"{row['astar_m']:.6f}",
                    f"{row['ratio']:.6f}",
                    int(row["collided"]),
                ]
            )


def read_per_env_csv(path: str | Path) -> list[dict[str, Any]]:
    """Read a per_env.csv back (for comparisons and reports)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such per-environment results file")
    rows: list[dict[str, Any]] = []
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        missing = set(PER_ENV_COLUMNS) - set(reader.fieldnames or ())
        if missing:
            raise ValueError(f"{path}: line 1: missing columns {sorted(missing)}")
        for line, raw in enumerate(reader, start=2):
            try:
                rows.append(
                    {
                        "env": raw["env"],
                        "success": bool(int(raw["success"])),
                        "steps": int(raw["steps"]),
                        "path_m": float(raw["path_m"]),
                        "astar_m": float(raw["astar_m"]),
                        "ratio": float(raw["ratio"]),
                        "collided": bool(int(raw["collided"])),
                    }
                )
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{path}: line {line}: {exc}") from None
    return rows


def write_experiment_run(
    out_dir: str | Path | None,
    run: ExperimentRun,
    *,
    extra_summary: dict[str, Any] | None = None,
    write_trajectories: bool = True,
    render: bool = True,
    grid_title: str | None = None,
) -> dict[str, Any]:
    """Write `run`'s result set into out_dir (None: nothing) with `write_experiment_files`.

    Returns what that returns plus `final_distance_m` (a list, centre to goal at the end), which is not
    written to summary.json.
    """
    written = write_experiment_files(
        out_dir,
        run.envs,
        [outcome.as_dict() for outcome in run.outcomes],
        run.trajectories,
        label=run.label,
        params=run.params,
        wall_s=run.wall_s,
        astar_convention=run.astar_convention,
        extra_summary=extra_summary,
        write_trajectories=write_trajectories,
        render=render,
        grid_title=grid_title,
    )
    written["final_distance_m"] = list(run.final_distance_m)
    return written


def write_experiment_files(
    out_dir: str | Path | None,
    envs: Sequence[Any],
    outcomes: Sequence[Mapping[str, Any]],
    trajectories: Sequence[np.ndarray] | None = None,
    *,
    label: str,
    params: Any,
    wall_s: float | None = None,
    astar_convention: str = ASTAR_GIVEN,
    extra_summary: dict[str, Any] | None = None,
    write_trajectories: bool = True,
    render: bool = True,
    grid_title: str | None = None,
) -> dict[str, Any]:
    """Write one result set (summary.json, per_env.csv, trajectories/, grid.png) into out_dir.

    `outcomes[i]` is environment i's result: success, steps, path_m, astar_m, ratio, collided (a slice of
    `write_experiment_run(...)["per_env"]` will do). Its `env` name is derived from `envs[i]` (unique,
    file-safe), which also names its trajectory file, so a slice of a larger batch gets the names it would
    get alone. summary.json holds label, the `summarize` figures, wall_s (omitted when None), params,
    astar_convention and extra_summary, in that order. Trajectories and grid.png need `trajectories`
    (the [T_i + 1, 2] arrays); grid.png is titled `grid_title` (default: label and `maze_set(envs)`)
    and carries a key; `out_dir=None` writes nothing. Returns the summary plus `per_env` (the rows as
    written) and `trajectories`.
    """
    envs = list(envs)
    if len(outcomes) != len(envs):
        raise ValueError(f"{label}: {len(outcomes)} results for {len(envs)} environments")
    seen: set[str] = set()
    names = [_safe_name(getattr(env, "name", "") or f"env_{i}", i, seen) for i, env in enumerate(envs)]
    # PER_ENV_COLUMNS starts with "env", so the rows keep the CSV's column order.
    rows = [
        {"env": name, **{column: outcome[column] for column in PER_ENV_COLUMNS[1:]}}
        for name, outcome in zip(names, outcomes, strict=True)
    ]
    success = np.array([row["success"] for row in rows], dtype=bool)
    summary: dict[str, Any] = {
        "label": label,
        **summarize(
            success,
            np.array([row["ratio"] for row in rows], dtype=np.float64),
            np.array([row["collided"] for row in rows], dtype=bool),
            np.array([row["steps"] for row in rows], dtype=np.int64),
        ),
    }
    if wall_s is not None:
        summary["wall_s"] = wall_s
    summary["params"] = _jsonable(params)
    summary["astar_convention"] = astar_convention
    if extra_summary:
        summary.update(_jsonable(extra_summary))

    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        # NaN (nothing succeeded) is written as null: bare NaN is not JSON for most parsers.
        (out / "summary.json").write_text(json.dumps(nan_to_null(summary), indent=2, allow_nan=False) + "\n")
        write_per_env_csv(out / "per_env.csv", rows)
        if write_trajectories and trajectories is not None:
            from footbot_sim.trajectory import write_trajectory_csv

            (out / "trajectories").mkdir(exist_ok=True)
            for name, xy in zip(names, trajectories, strict=True):
                write_trajectory_csv(out / "trajectories" / f"{name}.csv", xy)
        if render and trajectories is not None:
            radius = getattr(params, "success_radius_m", None)
            title = grid_title or f"{label} on {maze_set(envs)}"
            _render_grid(out / "grid.png", envs, trajectories, rows, radius, title)
    return {**summary, "per_env": rows, "trajectories": trajectories}


def _render_grid(
    path: Path,
    envs: Sequence[Any],
    trajectories: Sequence[np.ndarray],
    rows: Sequence[dict[str, Any]],
    success_radius_m: float | None,
    title: str,
) -> None:
    from footbot_sim.render import render_grid

    # Panel title: maze, outcome and traj/A* (the key says so; big sheets drop the "traj/A*" word).
    metric = "traj/A* " if len(rows) <= 36 else ""
    items = [
        (
            env,
            xy,
            bool(r["success"]),
            f"{r['env']} {'ok' if r['success'] else 'FAIL'} {metric}{r['ratio']:.2f}",
        )
        for env, xy, r in zip(envs, trajectories, rows, strict=True)
    ]
    # Square-ish sheet; smaller panels when there are many (209 envs -> 15 columns).
    ncols = max(1, min(15, math.ceil(math.sqrt(len(items)))))
    panel_in = 2.6 if len(items) <= 36 else 1.8
    render_grid(
        items, path, ncols, success_radius_m=success_radius_m, panel_in=panel_in, title=title, legend=True
    )
