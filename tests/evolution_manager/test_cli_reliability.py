"""Issue 15 items 6, 12, 13, 15 through the real `neatnav` dispatcher: one-line errors, never a
traceback; `--resume` says which options it ignores; bad test environments fail at the start."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from neatgru_controller.formats import format_original, read_original
from neatnav.cli import main

TINY = [
    "--experiment",
    "bearing",
    "--method",
    "neat",
    "--seed",
    "2",
    "--population",
    "6",
    "--trials",
    "1",
    "--time-limit-s",
    "5",
    "--test-envs",
    "none",
    "--quiet",
]


def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], pattern: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    assert err and pattern in err[-1], err


@pytest.mark.parametrize(
    "argv",
    [
        ["evolve", "--generations", "0"],
        ["evolve", "--trials", "0"],
        ["evolve", "--time-limit-s", "0"],
        ["evolve", "--time-limit-s", "inf"],
        ["ibug", "--time-limit-s", "inf"],
        ["evaluate", "--genome", "g", "--out", "o", "--time-limit-s", "inf"],
    ],
)
def test_zero_and_infinite_limits_are_errors(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    _one_line_error(capsys, argv, "error: argument")


def test_robot_name_is_checked(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["launch", "--env", "e.png", "--controller", "ibug", "--robot", "1bad"]
    _one_line_error(capsys, argv, "argument --robot: must be")


def test_huge_node_id_is_refused_by_show_and_evaluate(
    tmp_path: Path, genomes_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    genome = read_original(genomes_dir / "bearing_neat_gru" / "g1")
    last = genome.nodes[-1].id  # the highest id: renumbering it keeps the nodes sorted
    genome.nodes[-1].id = 2**63
    for gene in genome.connections:
        gene.in_id = 2**63 if gene.in_id == last else gene.in_id
        gene.out_id = 2**63 if gene.out_id == last else gene.out_id
    huge = tmp_path / "huge"
    huge.write_text(format_original(genome))  # format only: the writer's own check would refuse it
    _one_line_error(capsys, ["genome", "show", str(huge)], "must be an integer in [0, 2147483647]")
    _one_line_error(
        capsys,
        [
            "evaluate",
            "--genome",
            str(huge),
            "--out",
            str(tmp_path / "o"),
            "--envs",
            str(genomes_dir.parent / "datasets" / "kim209" / "envs" / "rand_env_1.png"),
        ],
        "must be an integer in [0, 2147483647]",
    )


def test_generate_size_is_bounded_with_progress(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "e.json")
    _one_line_error(
        capsys,
        ["env", "generate", "--seed", "1", "--size", "150", "--out", out],
        "--size must lie in (0, 60] m, got 150",
    )
    assert main(["env", "generate", "--seed", "22", "--size", "60", "--out", str(tmp_path / "e.json")]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == str(tmp_path / "e.json")
    assert "generating seed 22 (60 m)" in captured.err and "100 walk attempts so far" in captured.err


def test_output_piped_to_head_has_no_broken_pipe(kim209_dir: Path) -> None:
    files = [str(kim209_dir / f"rand_env_{i}.png") for i in range(1, 60)]
    command = [
        sys.executable,
        "-c",
        "import sys; from neatnav.cli import main; sys.exit(main())",
        "env",
        "astar",
        *files,
    ]
    producer = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert producer.stdout is not None and producer.stderr is not None
    first = producer.stdout.readline()
    producer.stdout.close()  # what `| head -1` does
    err = producer.stderr.read().decode()
    assert producer.wait(timeout=120) == 0
    assert first.startswith(b"{") and "Broken pipe" not in err and "Traceback" not in err


def test_empty_or_bad_test_envs_fail_at_the_start(
    tmp_path: Path, kim209_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    argv = ["evolve", *TINY[:-3], "--generations", "30", "--out", str(tmp_path / "run")]
    _one_line_error(capsys, [*argv, "--test-envs", str(empty), "--quiet"], "has no .png or .json")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "rand_env_1.png").write_bytes((kim209_dir / "rand_env_1.png").read_bytes())
    (bad / "rand_env_2.png").write_text("not a png")
    _one_line_error(capsys, [*argv, "--test-envs", str(bad), "--quiet"], "rand_env_2.png: not a readable")
    assert not (tmp_path / "run").exists()  # nothing was written: no generation ran


def test_resume_names_the_options_it_ignores(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["evolve", *TINY, "--generations", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    assert (
        main(
            [
                "evolve",
                "--resume",
                str(out),
                "--generations",
                "2",
                "--population",
                "50",
                "--trials",
                "3",
                "--quiet",
            ]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "--resume ignores --population, --trials" in err
    assert (out / "DONE").read_text().strip() == "2"  # --generations extends the run


@pytest.mark.parametrize("bad", ["inf", "nan", "1e400", "x"])
def test_report_reads_a_malformed_complete_row_without_a_traceback(tmp_path: Path, bad: str) -> None:
    from evolution_manager.report.discovery import load_run

    out = tmp_path / "runs" / "neat" / "seed_001"
    assert main(["evolve", *TINY, "--generations", "2", "--out", str(out)]) == 0
    lines = (out / "generations.csv").read_text().splitlines()
    fields = lines[-1].split(",")
    fields[0] = bad  # a complete row whose generation is not a finite number
    (out / "generations.csv").write_text("\n".join([*lines, ",".join(fields)]) + "\n")
    run = load_run(out, tmp_path / "runs")
    assert len(run.generations) == 2
    assert any("line 4" in note and "is not a number" in note for note in run.notes), run.notes
