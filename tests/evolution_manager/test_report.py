"""Reports from run directories: curves averaged over runs, winners against I-Bug, tables and PNGs."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.report.build import build_report
from evolution_manager.report.discovery import PAPER_IBUG, find_runs, load_ibug
from evolution_manager.report.figures import curves
from evolution_manager.report.tables import beats
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import TEST_COLUMNS, start_run
from toy_components import toy_config, toy_hooks

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _add_tests(run_dir: Path, rows: list[tuple[float, float, float]]) -> None:
    with open(run_dir / "test_evals.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=TEST_COLUMNS)
        writer.writeheader()
        for i, (success, mean, median) in enumerate(rows):
            writer.writerow(
                {
                    "generation": 25,
                    "label": f"g25_r{i + 1}",
                    "source_generation": 25,
                    "rank": i + 1,
                    "genome_id": i,
                    "train_fitness": 0.5,
                    "finishes": int(success * 209),
                    "n_envs": 209,
                    "success_rate": success,
                    "traj_astar_mean": mean,
                    "traj_astar_median": median,
                    "mean_fitness": 0.4,
                    "crashes": 0,
                    "genome_file": "genomes/best.json",
                }
            )


def _campaign(root: Path) -> Path:
    quiet = io.StringIO()
    for method in ("neat", "neat-gru"):
        for seed in (1, 2):
            start_run(
                toy_config(method=method, seed=seed, generations=6 + seed),
                root / method / f"seed_{seed:03d}",
                hooks=toy_hooks(),
                progress=quiet,
            )
    _add_tests(root / "neat-gru" / "seed_001", [(0.95, 2.0, 1.6), (0.94, 2.2, 1.8)])  # a 3-metric winner
    _add_tests(root / "neat-gru" / "seed_002", [(0.96, 2.3, 1.8)])  # 2 metrics only
    _add_tests(root / "neat" / "seed_001", [(0.80, 3.0, 2.0)])  # no winner
    return root


def test_beats_uses_strict_comparisons() -> None:
    row = {"success_rate": "0.95", "traj_astar_mean": "2.0", "traj_astar_median": "1.7"}
    assert beats(row, PAPER_IBUG, 2) and not beats(row, PAPER_IBUG, 3)
    assert not beats({**row, "success_rate": "0.933"}, PAPER_IBUG, 2)


def test_curves_average_runs_of_unequal_length(tmp_path: Path) -> None:
    runs = find_runs(_campaign(tmp_path))
    gru = [r for r in runs if r.config.method == "neat-gru"]
    got = curves(gru, "best")["neat-gru"]
    assert len(got) == 8  # seeds 1 and 2 ran 7 and 8 generations
    np.testing.assert_allclose(got[0], np.mean([r.column("best")[0] for r in gru]))
    assert got[-1] == gru[1].column("best")[-1]
    so_far = curves(gru, "best", cumulative_max=True)["neat-gru"]
    assert np.all(np.diff(so_far[:7]) >= 0)


def test_build_report_tables_and_figures(tmp_path: Path) -> None:
    root = _campaign(tmp_path / "campaign")
    written = build_report(root, root / "report", render_envs=0)
    names = {p.name for p in written}
    assert {"fitness_bearing.png", "test_vs_ibug_mean.png", "test_vs_ibug_median.png", "runs.md"} <= names
    for path in written:
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 5000
    summary = {(r["method"]): r for r in read_rows(root / "report" / "runs.csv") if r["seed"] == "1"}
    assert summary["neat-gru"]["2_metric_winners"] == "2" and summary["neat-gru"]["3_metric_winners"] == "1"
    text = (root / "report" / "summary.md").read_text()
    assert "| bearing | neat-gru | 2 | 2 | 1 | - |" in text
    assert "| bearing | neat | 2 | 0 | 0 | - |" in text
    fitness_rows = read_rows(root / "report" / "fitness_bearing.csv")
    assert {r["method"] for r in fitness_rows} == {"neat", "neat-gru"}


def test_ibug_summary_and_errors(tmp_path: Path) -> None:
    (tmp_path / "ibug").mkdir()
    (tmp_path / "ibug" / "summary.json").write_text(
        json.dumps({"success_rate": 0.9, "traj_astar_mean": 2.5, "traj_astar_median": 1.7})
    )
    assert load_ibug(tmp_path / "ibug")["label"] == "ibug"
    assert load_ibug(None)["traj_astar_mean"] == 2.4174
    (tmp_path / "ibug" / "summary.json").write_text(json.dumps({"success_rate": 0.9}))
    with pytest.raises(ValueError, match="traj_astar_mean"):
        load_ibug(tmp_path / "ibug")
    with pytest.raises(ValueError, match="no run directories"):
        find_runs(tmp_path)
