"""`neatnav bugs` end to end on a few kim mazes: the files, both path conventions, the noise sweep, I-Bug 2
equal to `neatnav ibug`, and one-line errors for bad input."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from footbot_sim.experiment_io import read_per_env_csv
from neatnav.cli import main

# A genome's result on the 209 mazes, as the replication report keeps it (the experiment format).
PAPER_G1 = Path(__file__).resolve().parents[2] / "results" / "controllers" / "paper_genome_g1"


@pytest.fixture(scope="module")
def mazes(kim209_dir) -> list[str]:
    return [str(kim209_dir / f"rand_env_{k}.png") for k in (1, 2, 3)]


@pytest.fixture(scope="module")
def bugs_run(mazes, tmp_path_factory):
    out = tmp_path_factory.mktemp("bugs")
    args = ["bugs", "--envs", *mazes, "--algorithms", "com,alg2,ibug2", "--noise", "fn:1", "--noise"]
    args += ["odometry:0.1", "--time-limit-s", "60", "--out", str(out), "--quiet", "--compare", str(PAPER_G1)]
    assert main(args) == 0
    return out


def test_files_and_both_conventions(bugs_run) -> None:
    out = bugs_run
    for name in ("per_maze.csv", "summary.json", "summary.md", "success_vs_noise.png", "ratio_boxplot.png"):
        assert (out / name).is_file(), name
    assert (out / "ratio_odometry.png").is_file() and (out / "ratio_fn.png").is_file()
    rows = list(csv.DictReader((out / "per_maze.csv").open()))
    # noise free 3 x 3, odometry (every algorithm) 3 x 3, fn (alg2 only) 3
    assert len(rows) == 21
    assert {(r["noise"], r["algorithm"]) for r in rows if r["noise"] == "fn"} == {("fn", "alg2")}
    for r in rows:
        astar = float(r["astar_m"])
        assert float(r["ratio_study"]) == pytest.approx(float(r["path_m"]) / astar, abs=2e-6)
        assert float(r["ratio_paper"]) == pytest.approx((float(r["path_m"]) + 1.0) / astar, abs=2e-6)
    summary = json.loads((out / "summary.json").read_text())
    com = next(e for e in summary["results"] if e["algorithm"] == "com" and e["noise"] == "none")
    assert com["study_success_percent"] == 61.5 and com["study_median_ratio"] == 1.66
    assert summary["noise_skipped"] == {"fn": ["com", "ibug2"], "odometry": []}
    fit = next(f for f in summary["logistic_fits"] if f["algorithm"] == "com" and f["noise"] == "odometry")
    assert fit["study_slope"] == -1.24 and [p["level"] for p in fit["curve"]] == [0.0, 0.1]
    table = (out / "summary.md").read_text()
    assert (
        "| Com |" in table
        and "Success % under odometry noise" in table
        and "Not reached by fn noise" in table
    )
    for algorithm in ("com", "alg2", "ibug2"):
        assert (out / "noise_free" / algorithm / "grid.png").is_file()
        assert len(read_per_env_csv(out / "noise_free" / algorithm / "per_env.csv")) == 3


def test_ibug2_is_neatnav_ibug(bugs_run, mazes, tmp_path) -> None:
    assert (
        main(
            [
                "ibug",
                "--envs",
                *mazes,
                "--time-limit-s",
                "60",
                "--out",
                str(tmp_path),
                "--quiet",
                "--no-render",
            ]
        )
        == 0
    )
    assert read_per_env_csv(bugs_run / "noise_free" / "ibug2" / "per_env.csv") == read_per_env_csv(
        tmp_path / "per_env.csv"
    )


def test_report_table_and_scatter(bugs_run, tmp_path) -> None:
    from evolution_manager.report.bug_zoo import comparison_rows, write_comparison

    rows = comparison_rows(bugs_run, others=[bugs_run / "noise_free" / "alg2", PAPER_G1])
    assert [(r["label"], r["kind"]) for r in rows] == [
        ("Com", "bug"),
        ("Alg2", "bug"),
        ("I-Bug 2", "ibug"),
        ("alg2", "bug"),  # a bug's result directory: the bug bridge's unclamped wheels
        ("paper_genome_g1", "evolved"),
    ]
    files = write_comparison(rows, tmp_path)
    assert all(f.is_file() for f in files) and "| Alg2 | bug | 3 |" in (tmp_path / "bug_zoo.md").read_text()
    # `--compare`: the same table and scatter beside the run, with the genome's row
    table = (bugs_run / "comparison" / "bug_zoo.md").read_text()
    assert (bugs_run / "comparison" / "bug_zoo.png").is_file()
    assert "| I-Bug 2 | ibug | 3 |" in table and "| paper_genome_g1 | evolved | 209 | 94.7 |" in table


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--algorithms", "com,tangentbug"], "argument --algorithms: unknown algorithm 'tangentbug'"),
        (["--noise", "gps:0.1"], "argument --noise: unknown noise kind 'gps'"),
        (["--noise", "odometry:-0.05"], "argument --noise: noise odometry: sigma -0.05 is negative"),
        (["--noise", "fn:0,1.2"], "argument --noise: noise fn: probability 1.2 outside [0, 1]"),
        (["--variant", "tidy"], "argument --variant: invalid choice: 'tidy'"),
    ],
)
def test_bad_input_is_one_line_naming_the_option(mazes, tmp_path, capsys, option, message) -> None:
    code = main(["bugs", "--envs", mazes[0], "--out", str(tmp_path / "o"), *option])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1] and "Traceback" not in "\n".join(err)
    assert not (tmp_path / "o").exists()


def test_help_is_fast_and_mirrors_the_library() -> None:
    probe = (
        "import argparse, sys\n"
        "import neatnav.commands.bugs as cli\n"
        "cli.add_arguments(argparse.ArgumentParser())\n"
        "print(sorted(m for m in ('numba', 'matplotlib', 'rclpy') if m in sys.modules))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
    import neatnav.commands.bugs as cli
    from ibug_controller.bugs import policy

    assert cli.ALGORITHMS == policy.ALGORITHMS and tuple(policy.NOISE_KINDS) == cli.NOISE_KINDS
    assert tuple(policy.VARIANTS) == cli.VARIANTS and cli.DISTANCES == policy.DISTANCES


def test_a_genome_under_the_zoos_distance_noise(mazes, tmp_path) -> None:
    """--genome: noise free it is the plain genome run (evolved settings, the mazes' own walls); under
    --noise distance it gets the zoo's goal-distance noise on its range input, in the same tables."""
    import numpy as np
    from conftest import shared_path
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.envset import load_environment_set
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import EVOLVED_12
    from footbot_sim.world import WorldBatch
    from neatgru_controller.formats import load_genome
    from neatgru_controller.policy import GenomePolicy

    genome = shared_path("genomes", "bearing_neat_gru", "g1")
    args = ["bugs", "--envs", *mazes[:2], "--algorithms", "com1", "--noise", "distance:3", "--genome"]
    args += [str(genome), "--time-limit-s", "60", "--out", str(tmp_path), "--quiet", "--no-render"]
    assert main(args) == 0
    rows = [r for r in csv.DictReader((tmp_path / "per_maze.csv").open()) if r["algorithm"] == "g1"]
    assert [(r["noise"], r["level"]) for r in rows] == [("none", "0")] * 2 + [("distance", "3")] * 2
    envs = load_environment_set(mazes[:2])
    policy = GenomePolicy.from_genomes([load_genome(genome)], np.zeros(2, dtype=np.int32), "bearing")
    plain = run_episodes(
        WorldBatch.from_environments(envs), EVOLVED_12, EpisodeParams(time_limit_ticks=600), policy, [0, 1]
    )
    assert [int(r["steps"]) for r in rows[:2]] == plain.steps.tolist()
    assert [float(r["path_m"]) for r in rows[:2]] == pytest.approx(plain.path_length_m.tolist(), abs=1e-6)
    assert [r["path_m"] for r in rows[2:]] != [r["path_m"] for r in rows[:2]]  # the noise changed the runs
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert {f["algorithm"] for f in summary["logistic_fits"]} == {"com1", "g1"}
    assert "| g1 |" in (tmp_path / "summary.md").read_text()
    assert not (tmp_path / "noise_free" / "g1").exists()  # the zoo's experiment folders only


def test_the_replication_report_sets_the_zoo_beside_its_controllers(bugs_run, tmp_path) -> None:
    """`neatnav report RUNS --bugs DIR`: the report gains the bug_zoo table and scatter (here a toy run
    without test mazes, so the zoo's own rows)."""
    import io

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "evolution_manager"))
    from evolution_manager.run.loop import start_run
    from toy_components import toy_config, toy_hooks

    root = tmp_path / "campaign"
    start_run(
        toy_config(generations=2), root / "neat-gru" / "seed_003", hooks=toy_hooks(), progress=io.StringIO()
    )
    assert main(["report", str(root), "--out", str(tmp_path / "report"), "--render-envs", "0"]) == 0
    assert not (tmp_path / "report" / "bug_zoo.csv").exists()  # without --bugs, the report is unchanged
    out = tmp_path / "report_bugs"
    assert main(["report", str(root), "--out", str(out), "--render-envs", "0", "--bugs", str(bugs_run)]) == 0
    rows = list(csv.DictReader((out / "bug_zoo.csv").open()))
    assert [(r["controller"], r["kind"]) for r in rows] == [
        ("Com", "bug"),
        ("Alg2", "bug"),
        ("I-Bug 2", "ibug"),
    ]
    assert (out / "bug_zoo.png").read_bytes()[:4] == b"\x89PNG"
    page = (out / "index.html").read_text()
    assert "Bug algorithms beside the evolved controllers" in page and "bug_zoo.png" in page


def test_a_no_bearing_genome_is_refused_before_anything_runs(mazes, genomes_dir, tmp_path, capsys) -> None:
    genome = genomes_dir / "no_bearing" / "g4"
    code = main(["bugs", "--envs", mazes[0], "--genome", str(genome), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "--genome:" in err[-1] and "is a no-bearing genome" in err[-1]
    assert not (tmp_path / "o").exists()
