"""One policy on a list of environments, one robot per environment, as one batch (docs/interfaces.md).

I-Bug and genome evaluation both write their results through `write_experiment_files` (which
`run_experiment` calls; a batch of several genomes writes one slice per genome), so that their files
compare line by line:

- `summary.json`: n, success_rate (0..1), traj_astar_mean / _median (over all environments, failures
  included), the same over successes only, quartiles, counts, label, wall_s, parameters;
- `per_env.csv`: env,success,steps,path_m,astar_m,ratio,collided (one row per environment, input order);
- `trajectories/<env>.csv` (footbot_sim.trajectory format) and `grid.png` (renders, failures marked).

The ratio is the paper's: (path length + 1 m) / A*, A* in the original convention (`astar_original_m`)
unless the caller passes its own lengths (e.g. the original's per-environment file).
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from footbot_sim.metrics import traj_astar_ratio

PER_ENV_COLUMNS = ("env", "success", "steps", "path_m", "astar_m", "ratio", "collided")


class ProgressBar:
    """Progress of a batch of episodes on stderr (a `run_episodes` progress callback).

    On a terminal it is a tqdm bar (robots finished, with the tick); in a log or a pipe it writes one plain
    line per update instead of carriage-return redraws: at most one per `log_every_s` seconds, plus the
    last one.
    """

    def __init__(
        self, total: int, label: str = "", stream: TextIO | None = None, log_every_s: float = 10.0
    ) -> None:
        self.total = max(total, 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.log_every_s = log_every_s
        self.started = time.perf_counter()
        self._last_line = self.started
        self._last: tuple[int, int] | None = None  # (tick, robots done) of the latest update
        self._printed: tuple[int, int] | None = None  # ... and of the latest plain line
        self._bar: Any = None
        isatty = getattr(self.stream, "isatty", None)
        if isatty is not None and isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, desc=label, unit="robot", file=self.stream, dynamic_ncols=True)

    def __call__(self, tick: int, n_done: int, *_: Any) -> None:
        """The progress callback: `tick` just simulated and `n_done` robots finished (n_total is ignored)."""
        self._last = (tick, n_done)
        if self._bar is not None:
            self._bar.set_postfix_str(f"tick {tick}", refresh=False)
            self._bar.update(n_done - self._bar.n)
            return
        now = time.perf_counter()
        if now - self._last_line >= self.log_every_s:
            self._last_line = now
            self._line(tick, n_done, now)

    def _line(self, tick: int, n_done: int, now: float) -> None:
        self._printed = (tick, n_done)
        self.stream.write(
            f"{self.label}: {n_done}/{self.total} robots done, tick {tick}, {now - self.started:.1f} s\n"
        )
        self.stream.flush()

    def close(self) -> None:
        """Close the bar, or write the last plain line if it was not printed yet."""
        if self._bar is not None:
            self._bar.close()
        elif self._last is not None and self._last != self._printed:
            self._line(*self._last, time.perf_counter())


def summarize(
    success: np.ndarray, ratios: np.ndarray, collided: np.ndarray, steps: np.ndarray
) -> dict[str, Any]:
    """The figures the paper reports (over all environments) plus a few diagnostics."""
    success = np.asarray(success, dtype=bool)
    n = int(success.size)
    ok = ratios[success]
    quartiles = np.percentile(ratios, [25, 50, 75]).tolist() if n else [math.nan] * 3
    return {
        "n": n,
        "n_success": int(success.sum()),
        "success_rate": float(success.mean()) if n else math.nan,
        "traj_astar_mean": float(np.mean(ratios)) if n else math.nan,
        "traj_astar_median": float(np.median(ratios)) if n else math.nan,
        "traj_astar_quartiles": [float(q) for q in quartiles],
        "traj_astar_mean_success": float(np.mean(ok)) if ok.size else math.nan,
        "traj_astar_median_success": float(np.median(ok)) if ok.size else math.nan,
        "n_collided": int(np.asarray(collided, dtype=bool).sum()),
        "steps_median_success": float(np.median(steps[success])) if ok.size else math.nan,
    }


def _resolve_policy(make_policy: Any, n: int) -> Any:
    # A BatchedPolicy has act(); anything else is a factory called with the number of robots.
    return make_policy if hasattr(make_policy, "act") else make_policy(n)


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


def write_per_env_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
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


ASTAR_ORIGINAL = "original (C++ A*, Manhattan heuristic)"
ASTAR_GIVEN = "given by the caller"


def run_experiment(
    envs: Sequence[Any],
    make_policy: Callable[[int], Any] | Any,
    sensors: Any,
    params: Any,
    out_dir: str | Path | None,
    *,
    label: str,
    progress: bool = True,
    write_trajectories: bool = True,
    astar_lengths_m: Sequence[float] | None = None,
    render: bool = True,
    extra_summary: dict[str, Any] | None = None,
    grid_title: str | None = None,
) -> dict[str, Any]:
    """Run one robot per environment as one batch; write the shared result files into out_dir.

    Returns the summary dict, plus `per_env` (the rows), `trajectories` (list of [T, 2] arrays or None)
    and `final_distance_m` (list, centre to goal at the end), which are not written to summary.json.
    `out_dir=None` computes without writing (write a slice later with `write_experiment_files`).
    """
    from footbot_sim.episode import run_episodes
    from footbot_sim.world import WorldBatch

    envs = list(envs)
    if not envs:
        raise ValueError(f"{label}: no environments to run")
    n = len(envs)
    if astar_lengths_m is None:
        from footbot_sim.astar import astar_original_m

        astar = np.array([astar_original_m(env) for env in envs], dtype=np.float64)
    else:
        astar = np.asarray(astar_lengths_m, dtype=np.float64)
        if astar.shape != (n,):
            raise ValueError(f"{label}: {astar.size} A* lengths for {n} environments")
    started = time.perf_counter()
    worlds = WorldBatch.from_environments(envs)
    policy = _resolve_policy(make_policy, n)
    from footbot_sim.policy import episode_params_for

    params = episode_params_for(policy, params)  # summary.json records what the episodes really used
    bar = ProgressBar(n, label) if progress else None
    results = run_episodes(
        worlds,
        sensors,
        params,
        policy,
        np.arange(n, dtype=np.int32),
        record_trajectories=write_trajectories or render,
        progress=bar,
    )
    if bar is not None:
        bar.close()
    wall_s = time.perf_counter() - started

    path_m = np.asarray(results.path_length_m, dtype=np.float64)
    ratios = traj_astar_ratio(path_m, astar)
    outcomes = [
        {
            "success": bool(results.success[i]),
            "steps": int(results.steps[i]),
            "path_m": float(path_m[i]),
            "astar_m": float(astar[i]),
            "ratio": float(ratios[i]),
            "collided": bool(results.collided[i]),
        }
        for i in range(n)
    ]
    written = write_experiment_files(
        out_dir,
        envs,
        outcomes,
        results.trajectories,
        label=label,
        params=params,
        wall_s=wall_s,
        astar_convention=ASTAR_ORIGINAL if astar_lengths_m is None else ASTAR_GIVEN,
        extra_summary=extra_summary,
        write_trajectories=write_trajectories,
        render=render,
        grid_title=grid_title,
    )
    written["final_distance_m"] = [float(d) for d in results.final_distance_m]
    return written


def write_experiment_files(
    out_dir: str | Path | None,
    envs: Sequence[Any],
    outcomes: Sequence[dict[str, Any]],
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
    `run_experiment(...)["per_env"]` will do). Its `env` name is derived from `envs[i]` (unique, file-safe),
    which also names its trajectory file, so a slice of a larger batch gets the names it would get alone.
    summary.json holds label, the `summarize` figures, wall_s (omitted when None), params,
    astar_convention and extra_summary, in that order. Trajectories and grid.png need `trajectories`
    (the [T_i + 1, 2] arrays); grid.png is titled `grid_title` (default: label and `maze_set(envs)`)
    and carries a key; `out_dir=None` writes nothing. Returns the summary plus `per_env` (the
    rows as written) and `trajectories`, the shape `run_experiment` returns.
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


def maze_set(envs: Sequence[Any]) -> str:
    """What a list of environments is, for titles: "48 mazes of kim209/envs", "3 generated mazes"."""
    sources = {Path(str(env.meta["source"])).parent for env in envs if "source" in getattr(env, "meta", {})}
    noun = "maze" if len(envs) == 1 else "mazes"
    if len(sources) == 1:
        directory = sources.pop()
        return f"{len(envs)} {noun} of {directory.parent.name}/{directory.name}"
    if all("generator" in getattr(env, "meta", {}) for env in envs):
        return f"{len(envs)} generated {noun}"
    return f"{len(envs)} environments"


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
