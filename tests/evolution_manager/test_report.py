"""Reports from run directories: bands over runs, winners, incomplete runs, and the report end to end."""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.report.build import build_report
from evolution_manager.report.discovery import PAPER_IBUG, find_runs, load_ibug
from evolution_manager.report.series import band
from evolution_manager.report.tables import beats, winners_table
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import TEST_COLUMNS, start_run
from neatnav.cli import main
from toy_components import toy_config, toy_hooks

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _add_tests(run_dir: Path, rows: list[tuple[float, float, float]]) -> None:
    with open(run_dir / "test_evals.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=TEST_COLUMNS)
        writer.writeheader()
        for i, (success, mean, median) in enumerate(rows):
            writer.writerow(
                {
                    "generation": 5,
                    "label": f"g5_r{i + 1}",
                    "source_generation": 5,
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


def _toy_campaign(root: Path) -> Path:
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


def test_band_over_runs_of_unequal_length(tmp_path: Path) -> None:
    runs = [r for r in find_runs(_toy_campaign(tmp_path)) if r.config.method == "neat-gru"]
    got = band(runs, "best")
    assert list(got.generation) == list(range(1, 9))  # seeds 1 and 2 ran 7 and 8 generations
    assert list(got.n_runs) == [2] * 7 + [1]
    first = [r.column("best")[0] for r in runs]
    assert got.median[0] == pytest.approx(np.median(first))
    assert (got.q25[0], got.q75[0]) == pytest.approx(tuple(np.percentile(first, [25, 75])))
    assert got.median[-1] == runs[1].column("best")[-1]
    so_far = band(runs, "best", cumulative_max=True)
    assert np.all(np.diff(so_far.median[:7]) >= 0)


def test_winners_table_counts_runs_and_tests_the_methods(tmp_path: Path) -> None:
    runs = find_runs(_toy_campaign(tmp_path))
    groups = {m: [r for r in runs if r.config.method == m] for m in ("neat", "neat-gru")}
    table = winners_table(groups, PAPER_IBUG)
    by_method = {row[0]: row for row in table.rows}
    assert by_method["neat"][1:3] == [2, 0] and by_method["neat-gru"][1:3] == [2, 2]
    assert by_method["neat-gru"][6] == 1  # one run with a 3-metric winner
    # Fisher: neat 0/2 against neat-gru 2/2 -> tables [[0, 2], [2, 0]] and [[2, 0], [0, 2]]: 2 of C(4, 2) = 6
    fisher = table.rows[-1]
    assert fisher[0].startswith("Fisher") and fisher[2] == pytest.approx(2 / 6)


def test_report_of_toy_runs_without_test_mazes(tmp_path: Path) -> None:
    root = _toy_campaign(tmp_path / "campaign")
    written = build_report(root, root / "report", render_envs=0)
    names = {p.name for p in written}
    assert {
        "fitness_bearing.png",
        "species_bearing.png",
        "test_vs_ibug_mean.png",
        "test_vs_ibug_median.png",
        "test_success_bearing.png",
        "runs.csv",
        "winners.csv",
        "index.html",
        "summary.md",
    } <= names
    for path in written:
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 5000
    runs = {r["run"]: r for r in read_rows(root / "report" / "runs.csv")}
    winner = runs["neat-gru/seed_001"]
    assert winner["2-metric winners"] == "2" and winner["3-metric winners"] == "1"
    # toy runs name no test mazes: winners are counted against the paper's I-Bug, and the page says so
    assert "I-Bug 2, paper" in (root / "report" / "index.html").read_text()


def _truncate_last_line(path: Path) -> None:
    text = path.read_text()
    path.write_text(text[: text.rstrip("\n").rfind("\n") + 15])  # cut into the last row


def test_incomplete_runs_are_marked_and_left_out_of_the_statistics(tmp_path: Path) -> None:
    root = _toy_campaign(tmp_path / "campaign")
    # a killed run (no DONE), and a run whose generations.csv was cut in the middle of a line
    (root / "neat" / "seed_002" / "DONE").unlink()
    cut = root / "neat-gru" / "seed_002" / "generations.csv"
    _truncate_last_line(cut)
    runs = {r.name: r for r in find_runs(root)}
    assert runs["neat/seed_002"].status == "incomplete: in progress or stopped: 8 of 8 generations"
    assert not runs["neat-gru/seed_002"].complete
    assert "generations.csv: line 9 is cut short" in runs["neat-gru/seed_002"].status
    assert len(runs["neat-gru/seed_002"].generations) == 7  # every whole row before the cut is kept
    # a row with a non-number: the rows before it are used, the rest ignored, the file and line named
    bad = root / "neat" / "seed_001" / "generations.csv"
    lines = bad.read_text().splitlines(keepends=True)
    lines[3] = re.sub(r"^3,[^,]*,", "3,oops,", lines[3])
    bad.write_text("".join(lines))
    run = {r.name: r for r in find_runs(root)}["neat/seed_001"]
    assert len(run.generations) == 2
    assert "generations.csv: line 4: best = 'oops' is not a number" in run.status
    build_report(root, root / "report", render_envs=0)
    page = (root / "report" / "index.html").read_text()
    assert "3 of 4 runs are incomplete" in page
    assert "includes 3 incomplete run(s)" in (root / "report" / "summary.md").read_text()  # under the titles
    winners = {r["method"]: r for r in read_rows(root / "report" / "winners.csv")}
    assert winners["neat-gru"]["runs"] == "1" and "neat" not in winners  # complete runs only


def test_report_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no run directories" in err
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "is not a directory" in capsys.readouterr().err
    # a report replaces its own previous output but never a foreign directory
    root = _toy_campaign(tmp_path / "campaign")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    assert main(["report", str(root), "--out", str(tmp_path / "mine")]) == 2
    assert "not a neatnav report" in capsys.readouterr().err and (tmp_path / "mine" / "notes.txt").exists()
    assert main(["report", str(root), "--out", str(tmp_path / "rep"), "--render-envs", "0"]) == 0
    assert main(["report", str(root), "--out", str(tmp_path / "rep"), "--render-envs", "0"]) == 0
    # a file the previous report did not write is never removed (issue 24): refused, the report kept
    (tmp_path / "rep" / "stale.png").write_text("old")
    assert main(["report", str(root), "--out", str(tmp_path / "rep"), "--render-envs", "0"]) == 2
    assert "stale.png" in capsys.readouterr().err and (tmp_path / "rep" / "index.html").exists()
    (tmp_path / "ibug").mkdir()
    (tmp_path / "ibug" / "summary.json").write_text(json.dumps({"success_rate": 0.9}))
    with pytest.raises(ValueError, match="traj_astar_mean"):
        load_ibug(tmp_path / "ibug")


# ---- end to end: a tiny real campaign, report through the CLI ---------------------------------------------
FIGURES = [
    "fitness_bearing.png",
    "species_bearing.png",
    "test_success_bearing.png",
    "test_vs_ibug_mean.png",
    "test_vs_ibug_median.png",
    "traj_astar_box.png",
    "head_to_head.png",
    "network_bearing_neat.png",
    "network_bearing_neat-gru.png",
    "fitness_no-bearing.png",
    "species_no-bearing.png",
    "max_so_far_no-bearing.png",
    "network_no-bearing_neat.png",
    "network_no-bearing_neat-gru.png",
]


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_report_end_to_end_on_a_tiny_campaign(tmp_path: Path, genomes_dir: Path) -> None:
    from footbot_sim.environment import generate_environment, save_environment

    envs = tmp_path / "envs"
    envs.mkdir()
    for i in (1, 2, 3):
        save_environment(generate_environment(100_000 + i), envs / f"gen_env_{i}.json")
    common = ["--population", "8", "--time-limit-s", "10", "--generations", "3", "--runs", "2"]
    runs = tmp_path / "runs"
    bearing = ["--test-every", "1", "--test-envs", str(envs), "--out", str(runs / "bearing")]
    assert main(["campaign", "--experiment", "bearing", *common, *bearing]) == 0
    assert main(["campaign", "--experiment", "no-bearing", *common, "--out", str(runs / "no-bearing")]) == 0
    paper = genomes_dir / "bearing_neat_gru"
    out = tmp_path / "report"
    assert (
        main(["report", str(runs), "--out", str(out), "--paper-genomes", str(paper), "--render-envs", "2"])
        == 0
    )
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC, name
    grids = sorted(p.parent.name for p in (out / "renders").glob("*/grid.png"))
    assert len(grids) == 1 + 2 + 5 + 2  # I-Bug, 2 bearing bests, 5 paper genomes, 2 no-bearing bests
    # every table has its rows
    assert len(_rows(out / "runs.csv")) == 8
    assert {r["status"] for r in _rows(out / "runs.csv")} == {"complete"}
    assert [r["method"] for r in _rows(out / "winners.csv")][:2] == ["neat", "neat-gru"]
    assert _rows(out / "winners.csv")[2]["method"].startswith("Fisher exact test")
    assert [r["generation"] for r in _rows(out / "test_success.csv")] == ["1", "2", "3"]
    assert all(r["p method"] == "exact" for r in _rows(out / "test_success.csv"))
    controllers = [r["controller"] for r in _rows(out / "controllers.csv")]
    assert controllers[0] == "I-Bug 2 (neatnav)" and len(controllers) == 1 + 2 + 5 + 1
    assert controllers[3:8] == [f"paper genome g{i}" for i in range(1, 6)]
    assert controllers[-1] == PAPER_IBUG["label"]
    assert all(r["mazes"] == "3" for r in _rows(out / "controllers.csv")[:-1])
    assert len(_rows(out / "head_to_head.csv")) == 3
    solved = [r["method"] for r in _rows(out / "solved_no-bearing.csv")]
    assert solved[:2] == ["neat", "neat-gru"] and solved[2].startswith("Fisher")
    assert len(list((out / "genomes").glob("*_best.json"))) == 8
    # each tested run's <run>_best.json is its best tested genome (what the tables call its best)
    for run in _rows(out / "runs.csv")[:4]:
        tests = _rows(runs / run["run"] / "test_evals.csv")
        top = max(tests, key=lambda t: (float(t["success_rate"]), -float(t["traj_astar_mean"])))
        best = out / "genomes" / f"{run['run'].replace('/', '__')}_best.json"
        assert best.read_bytes() == (runs / run["run"] / top["genome_file"]).read_bytes()
    # the paper's claims beside this report's, and the GRU nodes of every best genome and paper genome
    claims = _rows(out / "paper_vs_report.csv")
    assert len(claims) == 4 + 2 + 2 + 1 and all(r["this report"] != "not run" for r in claims)
    assert claims[-1]["the paper"].startswith("195/209 = 93.3 %")
    ibug = _rows(out / "controllers.csv")[0]
    assert claims[-1]["this report"].startswith(f"{ibug['successes']}/{ibug['mazes']} = ")
    gru = {(r["experiment"], r["method"]): r for r in _rows(out / "gru_nodes.csv")}
    assert gru[("bearing", "paper genomes")]["best genomes"] == "5"
    assert gru[("bearing", "paper genomes")]["with a GRU node"] == "5"
    assert (
        gru[("bearing", "neat")]["with a GRU node"] == gru[("no-bearing", "neat")]["with a GRU node"] == "0"
    )
    # the page shows every figure and names what made it; summary.md links the same images
    page = (out / "index.html").read_text()
    images = set(re.findall(r'<img src="([^"]+)"', page))
    assert {f for f in FIGURES} <= images and all((out / image).exists() for image in images)
    assert "neatnav campaign --experiment bearing" in page and "neatnav report" in page
    assert "neatnav 0." in page  # the version
    assert (
        "Size of this report: bearing 2 runs per method × 3 generations (the paper: 20 × 1000); no-bearing"
        in page
    )
    markdown = (out / "summary.md").read_text()
    assert set(re.findall(r"\]\(([^)]+\.png)\)", markdown)) == images
