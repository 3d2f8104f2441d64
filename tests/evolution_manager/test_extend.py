"""Extending runs and campaigns (identical to asking the larger size from the start); campaign progress."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from evolution_manager.run.campaign import make_spec, run_campaign
from evolution_manager.run.csvlog import read_rows
from evolution_manager.run.loop import FITNESS_COLUMNS
from evolution_manager.run.progress import CampaignProgress, thread_budget
from neatnav.cli import main


def _fitness(run_dir: Path) -> list[list[str]]:
    return [[row[c] for c in FITNESS_COLUMNS] for row in read_rows(run_dir / "generations.csv")]


def _same_run(a: Path, b: Path) -> None:
    """Everything a run computes is equal (timing columns and provenance notes aside)."""
    assert _fitness(a) == _fitness(b)
    if (a / "test_evals.csv").exists():
        assert (a / "test_evals.csv").read_text() == (b / "test_evals.csv").read_text()
    genomes_a = sorted(p.relative_to(a) for p in (a / "genomes").rglob("*.json"))
    assert genomes_a == sorted(p.relative_to(b) for p in (b / "genomes").rglob("*.json"))
    for rel in genomes_a:
        assert json.loads((a / rel).read_text()) == json.loads((b / rel).read_text()), rel
    assert (a / "DONE").read_text() == (b / "DONE").read_text()


@pytest.fixture(scope="module")
def test_envs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from footbot_sim.environment import generate_environment, save_environment

    directory = tmp_path_factory.mktemp("envs")
    for i in (1, 2, 3):
        save_environment(generate_environment(100_000 + i), directory / f"gen_env_{i}.json")
    return directory


@pytest.mark.parametrize("experiment", ["bearing", "no-bearing"])
def test_evolve_resume_extends_a_finished_run_identically(
    tmp_path: Path, test_envs: Path, experiment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    common = [
        "evolve",
        "--experiment",
        experiment,
        "--method",
        "neat-gru",
        "--seed",
        "3",
        "--population",
        "8",
        "--time-limit-s",
        "10",
        "--checkpoint-every",
        "2",
        "--quiet",
    ]
    if experiment == "bearing":  # test evaluations at generations 2 and 4 (one after the extension)
        common += ["--test-every", "2", "--test-envs", str(test_envs)]
    assert main([*common, "--generations", "5", "--out", str(tmp_path / "full")]) == 0
    # 3 generations (the last checkpoint is the final one, not a multiple of 2), then extended to 5
    assert main([*common, "--generations", "3", "--out", str(tmp_path / "short")]) == 0
    assert main(["evolve", "--resume", str(tmp_path / "short"), "--generations", "5", "--quiet"]) == 0
    _same_run(tmp_path / "full", tmp_path / "short")
    assert "generations = 5" in (tmp_path / "short" / "config.toml").read_text()
    # a run cannot be shortened; asking for its own length changes nothing
    capsys.readouterr()
    assert main(["evolve", "--resume", str(tmp_path / "short"), "--generations", "4"]) == 2
    assert "cannot shorten" in capsys.readouterr().err
    assert main(["evolve", "--resume", str(tmp_path / "short"), "--generations", "5", "--quiet"]) == 0
    _same_run(tmp_path / "full", tmp_path / "short")


def _spec(runs: int, generations: int, **extra: object):
    return make_spec(
        "no-bearing",
        ["neat", "neat-gru"],
        runs,
        1,
        generations=generations,
        population=8,
        time_limit_s=10.0,
        checkpoint_every=2,
        **extra,
    )


def test_campaign_extends_runs_and_generations_identically(tmp_path: Path) -> None:
    log = io.StringIO()
    run_campaign(_spec(1, 3), tmp_path / "grown", jobs=2, progress=log)
    status = run_campaign(_spec(2, 5), tmp_path / "grown", jobs=2, progress=log)
    assert "extending (runs per method 1 -> 2, generations 3 -> 5)" in log.getvalue()
    assert status[str(tmp_path / "grown" / "neat" / "seed_001")] == "extended to 5 generations"
    assert status[str(tmp_path / "grown" / "neat" / "seed_002")] == "finished"
    run_campaign(_spec(2, 5), tmp_path / "direct", jobs=2, progress=log)
    for run in ("neat/seed_001", "neat-gru/seed_001", "neat/seed_002", "neat-gru/seed_002"):
        _same_run(tmp_path / "direct" / run, tmp_path / "grown" / run)
    # asking the same again does nothing; fewer runs, fewer generations or other settings are refused
    again = run_campaign(_spec(2, 5), tmp_path / "grown", jobs=2, progress=log)
    assert set(again.values()) == {"already done"}
    unset = run_campaign(_spec(2, 0), tmp_path / "grown", jobs=2, progress=log)  # no --generations: keep 5
    assert set(unset.values()) == {"already done"}
    for spec, message in (
        (_spec(1, 5), "cannot remove runs"),
        (_spec(2, 4), "cannot shorten"),
        (_spec(2, 5, aggregation="median"), "another campaign"),
    ):
        with pytest.raises(ValueError, match=message):
            run_campaign(spec, tmp_path / "grown", jobs=2, progress=log)


def test_campaign_progress_line_and_eta(tmp_path: Path) -> None:
    runs = {str(tmp_path / m / "seed_001"): 10 for m in ("neat", "neat-gru")}
    runs[str(tmp_path / "neat" / "seed_002")] = 10
    for run in runs:
        Path(run).mkdir(parents=True)

    def write(run: str, generations: int) -> None:
        rows = "".join(f"{g},0\n" for g in range(1, generations + 1))
        (Path(run) / "generations.csv").write_text("generation,best\n" + rows + "5,0.")  # last line cut

    now = [0.0]
    progress = CampaignProgress(runs, tmp_path, clock=lambda: now[0])
    first, second, third = runs
    line = progress.line([first, second], set())
    assert line == (
        "campaign 0/3 done, 2 running (neat/seed_001 gen 0/10, neat-gru/seed_001 gen 0/10), 1 left, ETA ?"
    )
    # after the first generation of each running job (compile, start-up) the rate is measured
    write(first, 1)
    write(second, 1)
    now[0] = 30.0
    assert progress.line([first, second], set()).endswith("ETA ?")
    write(first, 4)
    write(second, 3)
    now[0] = 40.0  # 5 generations in 10 s; 10 + 10 + 10 - 4 - 3 = 23 left -> 46 s
    assert progress.line([first, second], set()) == (
        "campaign 0/3 done, 2 running (neat/seed_001 gen 4/10, neat-gru/seed_001 gen 3/10), 1 left, ETA 0m46s"
    )
    assert progress.line([third], {first, second}).startswith("campaign 2/3 done, 1 running")


def test_thread_budget_never_oversubscribes_or_says_why() -> None:
    assert thread_budget(2, cores=2) == (1, "")
    assert thread_budget(1, cores=2) == (2, "")
    assert thread_budget(3, cores=8) == (2, "")
    threads, note = thread_budget(4, cores=2)
    assert threads == 1 and "oversubscribed" in note and "--jobs 2" in note
