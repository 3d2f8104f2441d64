"""`neatnav genome show|render|convert` and `neatnav evaluate`, run in-process through the CLI dispatcher."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.experiment.fitness import no_bearing_fitness
from neatgru_controller.formats import read_json, read_original
from neatnav.cli import main
from neatnav.commands.evaluate import genome_names


def test_show_prints_the_structure(genomes_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["genome", "show", str(genomes_dir / "bearing_neat_gru/g1")]) == 0
    out = capsys.readouterr().out
    assert "nodes:    37 (bias 1, input 15, output 2, hidden 12, gru 7)" in out
    assert "format:   original NEAT-GRU text (genomestart ... genomeend)" in out
    assert "from:" not in out  # not converted
    genome = read_original(genomes_dir / "bearing_neat_gru/g1")
    enabled = sum(c.enabled for c in genome.connections)
    assert f"genes:    108 (enabled {enabled}, disabled {108 - enabled}," in out
    assert "outputs:  2 [17, 18]" in out


def test_show_json_and_convert_round_trip(genomes_dir: Path, tmp_path: Path, capsys) -> None:
    source = genomes_dir / "no_bearing/g4"
    assert main(["genome", "convert", str(source), "--out", str(tmp_path / "g4.json")]) == 0
    assert main(["genome", "convert", str(tmp_path / "g4.json"), "--out", str(tmp_path / "g4.txt")]) == 0
    assert (tmp_path / "g4.txt").read_bytes() == source.read_bytes()
    assert read_json(tmp_path / "g4.json").nodes == read_original(source).nodes
    capsys.readouterr()
    assert main(["genome", "show", "--json", str(tmp_path / "g4.json")]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["nodes_by_kind"]["gru"] == 3 and info["inputs"] == [1, 2] and info["outputs"] == [3, 4]
    assert info["format"] == "neatnav JSON (neatnav-genome)"  # what the file is
    assert info["converted_from"] == "original NEAT-GRU text (genomestart ... genomeend)"  # provenance


def test_render_writes_a_png(genomes_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "sub" / "g1.png"
    assert main(["genome", "render", str(genomes_dir / "bearing_neat_gru/g1"), "--out", str(out)]) == 0
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG") and len(data) > 20_000
    jpg = str(tmp_path / "x.jpg")
    assert main(["genome", "render", str(genomes_dir / "bearing_neat_gru/g1"), "--out", jpg]) == 2


def test_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad"
    bad.write_text("genomestart 1\nnode 1 0 1 3\nbogus 2\ngenomeend 1\n")
    assert main(["genome", "show", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:3: unknown token 'bogus'" in err and "Traceback" not in err
    assert main(["genome", "show", str(tmp_path / "missing")]) == 2
    assert "genome file not found" in capsys.readouterr().err


def test_genome_show_does_not_import_numba_or_matplotlib(genomes_dir: Path) -> None:
    code = (
        "import sys; from neatnav.cli import main; "
        f"main(['genome', 'show', {str(genomes_dir / 'no_bearing/g4')!r}]); "
        "print('heavy:', sorted(m for m in ('numba', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "heavy: []" in out


def test_genome_names_are_unique() -> None:
    paths = [Path("a/g1"), Path("b/g1"), Path("a/g2.json"), Path("a/g2.json")]
    assert genome_names(paths) == ["a_g1", "b_g1", "a_g2", "a_g2_2"]


def test_no_bearing_fitness_rule() -> None:
    d = np.hypot(14.0, 14.0)
    fitness = no_bearing_fitness(np.array([d - 2.0, d - 2.0]), np.array([False, True]))
    assert fitness.tolist() == pytest.approx([8.0, 0.008])


def test_evaluate_no_bearing_writes_the_experiment_files(genomes_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "nb"
    argv = [
        "evaluate",
        "--genome",
        str(genomes_dir / "no_bearing/g4"),
        "--out",
        str(out),
        "--quiet",
        "--no-render",
        "--time-limit-s",
        "3",
    ]
    assert main(argv) == 0
    # One genome gets the layout of many: OUT/<name>/ plus OUT/genomes.csv.
    assert [r["genome"] for r in csv.DictReader((out / "genomes.csv").open())] == ["g4"]
    out = out / "g4"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n"] == 5 and summary["experiment"] == "no-bearing"
    assert summary["params"]["time_limit_ticks"] == 30
    rows = list(csv.DictReader((out / "per_env.csv").open()))
    assert [r["env"] for r in rows] == ["yaw_0", "yaw_90", "yaw_180", "yaw_270", "yaw_225"]
    assert all(int(r["steps"]) == 30 for r in rows)
    assert len(summary["final_distance_m"]) == 5
    assert len(list((out / "trajectories").glob("*.csv"))) == 5


def test_evaluate_several_genomes_in_one_batch(genomes_dir: Path, kim209_dir: Path, tmp_path: Path) -> None:
    genomes = [str(genomes_dir / f"bearing_neat_gru/g{i}") for i in (1, 2)]
    envs = [str(kim209_dir / f"rand_env_{i}.png") for i in (1, 2)]
    out = tmp_path / "multi"
    argv = [
        "evaluate",
        "--genome",
        *genomes,
        "--envs",
        *envs,
        "--out",
        str(out),
        "--quiet",
        "--no-render",
        "--time-limit-s",
        "2",
        "--astar-file",
        str(kim209_dir.parent / "astar_lengths.txt"),
    ]
    assert main(argv) == 0
    table = list(csv.DictReader((out / "genomes.csv").open()))
    assert [r["genome"] for r in table] == ["g1", "g2"]
    for name in ("g1", "g2"):
        rows = list(csv.DictReader((out / name / "per_env.csv").open()))
        assert [r["env"] for r in rows] == ["rand_env_1", "rand_env_2"]
        assert [float(r["astar_m"]) for r in rows] == [13.8995, 13.548]
        summary = json.loads((out / name / "summary.json").read_text())
        assert summary["genome"].endswith(name) and summary["n"] == 2
    # the genomes behave differently, so the batch did not mix them up
    g1 = (out / "g1" / "trajectories" / "rand_env_1.csv").read_text()
    assert g1 != (out / "g2" / "trajectories" / "rand_env_1.csv").read_text()


def test_evaluate_rejects_bad_input(genomes_dir: Path, tmp_path: Path, capsys) -> None:
    g1 = str(genomes_dir / "bearing_neat_gru/g1")
    assert main(["evaluate", "--genome", g1, "--out", str(tmp_path)]) == 2
    assert "--envs: the bearing experiment needs" in capsys.readouterr().err
    nb = str(genomes_dir / "no_bearing/g4")
    assert main(["evaluate", "--genome", g1, nb, "--out", str(tmp_path)]) == 2
    assert "different input counts" in capsys.readouterr().err
