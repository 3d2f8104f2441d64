"""`neatnav demo` end to end on tiny sizes, with generated test environments (no ../shared needed)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from neatnav.cli import main


def test_demo_without_kim_generates_envs_and_reports(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("NEATNAV_SHARED", str(tmp_path / "no_shared"))
    out = tmp_path / "demo"
    args = [
        "demo",
        "--out",
        str(out),
        "--generations",
        "2",
        "--population",
        "8",
        "--trials",
        "2",
        "--time-limit-s",
        "10",
        "--n-test",
        "3",
        "--backend",
        "inprocess",
    ]
    assert main(args) == 0
    assert len(list((out / "test_envs").glob("*.json"))) == 3
    for name in ("fitness_bearing.png", "test_vs_ibug_mean.png", "summary.md", "demo.md"):
        assert (out / "report" / name).stat().st_size > 0
    assert (out / "report" / "index.html").stat().st_size > 0
    grids = list((out / "report" / "renders").glob("*/grid.png"))
    assert len(grids) == 2  # I-Bug and the run's best (no ../shared: no paper genomes)
    summaries = [json.loads(p.read_text()) for p in (out / "report" / "controllers").glob("*/summary.json")]
    assert len(summaries) == 2 and {s["n"] for s in summaries} == {3}
    demo = (out / "report" / "demo.md").read_text()
    assert "| I-Bug 2 (neatnav) |" in demo and "| neat-gru best (run/" in demo and "results/" in demo
    assert "| paper genome" not in demo
    # every row says on how many mazes it was scored; the selection on the test set is said plainly
    assert "| I-Bug 2 (neatnav) | 3 |" in demo and "| controller | mazes |" in demo
    best = re.search(r"\| neat-gru best \(run/(g\d+_r\d+)\) \| 3 \|", demo)
    assert best is not None and "'neat-gru best' is selected on the test set" in demo
    # the genome the table calls best is the report's genomes/run_best.json, and the page names it
    assert "That genome is genomes/run_best.json" in demo
    tested = out / "run" / "genomes" / "tested" / f"{best.group(1)}.json"
    assert (out / "report" / "genomes" / "run_best.json").read_bytes() == tested.read_bytes()
    assert (
        "Size of this report: bearing 1 run per method × 2 generations"
        in (out / "report" / "index.html").read_text()
    )
    images = re.findall(r"\]\(([^)]+\.png)\)", demo)
    assert "head_to_head.png" in images and all((out / "report" / i).exists() for i in images)
    # A second demo replaces its own output; a foreign directory is refused.
    assert main(args) == 0
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "keep.txt").write_text("x")
    assert main(["demo", "--out", str(tmp_path / "other")]) == 2
    assert (tmp_path / "other" / "keep.txt").exists()
