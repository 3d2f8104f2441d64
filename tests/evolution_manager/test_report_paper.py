"""The report's size banner, the "paper vs this report" table, GRU counts, best-genome files and the stamp."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import shutil
import subprocess
from pathlib import Path

import pytest
from evolution_manager.report.build import build_report, training_caption
from evolution_manager.report.discovery import find_runs
from evolution_manager.report.figures import integer_generations, method_legend, trials_per_generation
from evolution_manager.report.paper import (
    PAPER_SIZE,
    interval_text,
    size_banner,
    smallest_fisher_p,
    what_runs_can_show,
)
from evolution_manager.report.provenance import source_tree_hash
from evolution_manager.report.series import by_method
from evolution_manager.report.tables import gru_usage
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import start_run
from test_report import _add_tests, _toy_campaign
from toy_components import toy_config, toy_hooks

Z = 1.959963984540054


def _wilson(k: int, n: int) -> tuple[float, float]:
    """The Wilson score interval written out (the textbook formula, independent of report.stats)."""
    p = k / n
    centre = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)
    half = Z * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n)) / (1 + Z * Z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def test_interval_text_gives_the_count_and_its_wilson_interval() -> None:
    low, high = _wilson(3, 20)
    assert interval_text(3, 20) == f"3/20 = 15 % [{100 * low:.3g}, {100 * high:.3g}]"
    assert interval_text(3, 20) == "3/20 = 15 % [5.24, 36]"
    assert interval_text(0, 3) == "0/3 = 0 % [0, 56.1]"  # k = 0: the lower bound is exactly 0
    assert interval_text(10, 10).endswith("[72.2, 100]")
    assert interval_text(0, 0) == "no runs"


def test_smallest_fisher_p_bounds_what_few_runs_can_show() -> None:
    # all 3 against none of 3: the one most extreme table of C(6, 3) = 20, two-sided: 2 / 20
    assert smallest_fisher_p(3, 3) == pytest.approx(0.1)
    assert smallest_fisher_p(20, 20) < 1e-10
    assert smallest_fisher_p(0, 3) == 1.0


def test_size_banner_names_this_report_and_the_papers_size(tmp_path: Path) -> None:
    runs = find_runs(_toy_campaign(tmp_path))
    banner = size_banner(runs)
    assert banner.startswith("Size of this report: bearing 2 runs per method × 7–8 generations")
    assert f"(the paper: {PAPER_SIZE['bearing'][0]} × {PAPER_SIZE['bearing'][1]})" in banner
    assert "reduced run" in banner
    # at the paper's size the banner says the size and nothing about a reduced run
    full = []
    for run in runs:
        config = dataclasses.replace(run.config, generations=1000)
        full += [dataclasses.replace(run, config=config, name=f"{run.name}/{i}") for i in range(10)]
    banner = size_banner(full)
    assert "bearing 20 runs per method × 1000 generations (the paper: 20 × 1000)." in banner
    assert "reduced" not in banner


def test_what_runs_can_show_at_three_runs(tmp_path: Path) -> None:
    quiet = io.StringIO()
    for method in ("neat", "neat-gru"):
        for seed in (1, 2, 3):
            start_run(
                toy_config(method=method, seed=seed, generations=3),
                tmp_path / method / f"seed_{seed:03d}",
                hooks=toy_hooks(),
                progress=quiet,
            )
    groups = {"bearing": by_method(find_runs(tmp_path))}
    text = what_runs_can_show(groups)
    low, high = _wilson(0, 3)
    assert f"0/3 still allows {100 * high:.0f} %" in text
    assert "even all 3 against none of 3 gives Fisher p = 0.1 (at least 0.05)" in text
    assert "not whether the paper's counts over 20 runs of 1000 generations hold" in text
    assert "3/20 against 10/20" in text  # the paper's own counts, for scale


def test_report_page_has_the_banner_and_the_paper_vs_report_table(tmp_path: Path) -> None:
    root = _toy_campaign(tmp_path / "campaign")
    build_report(root, root / "report", render_envs=0)
    page = (root / "report" / "index.html").read_text()
    markdown = (root / "report" / "summary.md").read_text()
    # the banner is the first thing under the title, on both pages
    title_end = page.index("</h1>")
    assert page.index('<p class="banner">Size of this report: bearing 2 runs per method') == title_end + 6
    assert markdown.splitlines()[2].startswith("> **Size of this report: bearing 2 runs per method")
    assert "(the paper: 20 × 1000)" in page and "(the paper: 20 × 1000)" in markdown
    # the table: every claim of the paper, its count beside this report's, Wilson intervals on both
    assert "<h3>The paper vs this report</h3>" in page and "### The paper vs this report" in markdown
    rows = read_rows(root / "report" / "paper_vs_report.csv")
    claims = {(r["claim"].split(" (")[0], r["method"]): r for r in rows}
    two = claims[("bearing: runs with a 2-metric winner", "neat-gru")]
    assert two["the paper"] == "10/20 = 50 % [29.9, 70.1]"
    low, high = _wilson(2, 2)  # both neat-gru toy runs hold a 2-metric winner, one a 3-metric winner
    assert two["this report"] == f"2/2 = 100 % [{100 * low:.3g}, {100 * high:.3g}]"
    assert claims[("bearing: runs with a 3-metric winner", "neat-gru")]["this report"].startswith(
        "1/2 = 50 %"
    )
    assert claims[("bearing: runs with a 2-metric winner", "neat")]["the paper"].startswith("3/20 = 15 %")
    assert claims[("bearing: runs with a 3-metric winner", "neat")]["this report"].startswith("0/2 = 0 % [0,")
    assert claims[("no-bearing: runs that solved the task", "neat-gru")]["the paper"].startswith("10/10")
    assert claims[("no-bearing: runs that solved the task", "neat")]["this report"] == "not run"
    g89 = claims[("bearing: a G89-like genome", "neat-gru")]
    assert (
        g89["the paper"].startswith("G89: 196/209 = 93.8 %")
        and "mean 1.9024, median 1.5459" in g89["the paper"]
    )
    # the 3-metric winner with the lowest mean: seed_001's (0.95, 2.0, 1.6) on 209 mazes
    assert (
        g89["this report"].startswith("neat-gru/seed_001/g5_r1: 198/209")
        and "mean 2.0000" in g89["this report"]
    )
    g8 = claims[("bearing: a G8-like genome", "neat-gru")]
    assert g8["this report"].startswith("neat-gru/seed_002/g5_r1: 200/209")  # the most successes
    assert all(r["this report's size"] == "2 runs per method × 7–8 generations" for r in rows[:4])
    assert "Fisher p = 0.33 (at least 0.05)" in page  # what 2 runs per method can show
    # the scatter plot's caption: each method's colour, and what a point below traj/A* 1 is
    assert "each method in its colour (neat blue circles, neat-gru orange triangles)" in page
    assert "a point below 1 (the red line) is not shorter than A*" in page


def test_no_winner_names_the_best_tested_genome(tmp_path: Path) -> None:
    root = _toy_campaign(tmp_path / "campaign")
    for seed in (1, 2):
        _add_tests(root / "neat-gru" / f"seed_{seed:03d}", [(0.5 + seed / 10, 3.0, 2.5)])
    build_report(root, root / "report", render_envs=0)
    rows = {r["claim"].split(" (")[0]: r for r in read_rows(root / "report" / "paper_vs_report.csv")}
    text = rows["bearing: a G89-like genome"]["this report"]
    assert text.startswith("none of 2 tested genomes; the best tested: neat-gru/seed_002/g5_r1: 146/209")


def test_gru_usage_counts_the_gru_nodes_of_a_genome(genomes_dir: Path) -> None:
    path = genomes_dir / "bearing_neat_gru" / "g1"
    lines = path.read_text().splitlines()
    grus = sum(line.startswith("nodegru ") for line in lines)
    total, connected, hidden = gru_usage(path)
    assert total == grus and grus > 0 and 0 <= connected <= total
    assert hidden == sum(line.startswith("node ") and line.split()[-1] == "0" for line in lines)


def test_gru_table_and_best_genome_files_of_a_report(tmp_path: Path) -> None:
    root = _toy_campaign(tmp_path / "campaign")
    # neat-gru/seed_001's tests name a tested genome file of their own (as real runs do)
    run = root / "neat-gru" / "seed_001"
    (run / "genomes" / "tested").mkdir()
    shutil.copyfile(run / "genomes" / "best.json", run / "genomes" / "tested" / "g5_r1.json")
    tests = (run / "test_evals.csv").read_text()
    (run / "test_evals.csv").write_text(tests.replace("genomes/best.json", "genomes/tested/g5_r1.json"))
    build_report(root, root / "report", render_envs=0)
    rows = {r["method"]: r for r in read_rows(root / "report" / "gru_nodes.csv")}
    assert set(rows) == {"neat", "neat-gru"}
    assert rows["neat"]["best genomes"] == "2" and rows["neat"]["with a GRU node"] == "0"
    assert rows["neat-gru"]["genomes"] == "neat-gru/seed_001 neat-gru/seed_002"
    page = (root / "report" / "index.html").read_text()
    assert "<h2>GRU nodes in the best genomes</h2>" in page
    assert page.count(">Every run<") == 1  # one heading; the table under it has its own title
    # <run>_best.json is the genome the tables call the run's best; the training best is named beside it
    genomes = root / "report" / "genomes"
    about = json.loads((genomes / "README.json").read_text())["files"]
    assert about["neat-gru__seed_001_best.json"].endswith("best tested genome (genomes/tested/g5_r1.json)")
    assert about["neat-gru__seed_001_best_training.json"].endswith(
        "best by training fitness (genomes/best.json)"
    )
    assert "neat__seed_001_best_training.json" not in about  # its tests name best.json itself
    assert sorted(p.name for p in genomes.glob("*.json")) == sorted([*about, "README.json"])


def test_generation_axes_and_training_captions() -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    ax = Figure().subplots()
    ax.plot([1, 2, 3], [0.1, 0.3, 0.2])
    integer_generations(ax)
    assert isinstance(ax.xaxis.get_major_locator(), MaxNLocator)
    assert all(float(t).is_integer() for t in ax.get_xticks())
    no_bearing = training_caption("no-bearing")
    assert "the same trials: one arena, the 5 start headings" in no_bearing and "new every" not in no_bearing
    assert "new every generation" in training_caption("bearing")
    assert "the same every generation" in trials_per_generation("no-bearing")
    assert method_legend(["neat", "neat-gru"]) == "neat blue circles, neat-gru orange triangles"


def test_source_tree_hash_is_gits(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    (repo / "src" / "pkg" / "sub").mkdir(parents=True)
    (repo / "src" / "pkg" / "a.py").write_text("a = 1\n")
    (repo / "src" / "pkg" / "sub" / "b.txt").write_bytes(b"\x00bytes\n")
    (repo / "src" / "pkg-x.py").write_text("x\n")  # sorts between "pkg" and "pkg/" as git sorts
    tool = repo / "src" / "run.sh"
    tool.write_text("#!/bin/sh\n")
    tool.chmod(0o755)

    def git(*args: str) -> str:
        env = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t"}
        env |= {"GIT_COMMITTER_EMAIL": "t@t", "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
        done = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stderr
        return done.stdout.strip()

    git("init", "-q")
    git("add", "-A")
    git("commit", "-q", "-m", "x")
    files = git("ls-files", "--", "src").splitlines()
    assert source_tree_hash(repo, "src", files) == git("rev-parse", "HEAD:src")
    (repo / "src" / "pkg" / "a.py").write_text("a = 2\n")  # changed on disk: another tree
    assert source_tree_hash(repo, "src", files) != git("rev-parse", "HEAD:src")
