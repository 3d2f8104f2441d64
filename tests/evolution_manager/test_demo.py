"""`neatnav demo` end to end on tiny sizes, with generated test environments (no ../shared needed)."""

from __future__ import annotations

import json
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
        "--time-limit",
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
    assert (out / "report" / "renders" / "bearing_neat-gru" / "grid.png").exists()
    ibug = json.loads((out / "ibug" / "summary.json").read_text())
    best = json.loads((out / "best_genome" / "summary.json").read_text())
    assert ibug["n"] == best["n"] == 3
    assert "I-Bug 2" in (out / "report" / "demo.md").read_text()
    # A second demo replaces its own output; a foreign directory is refused.
    assert main(args) == 0
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "keep.txt").write_text("x")
    assert main(["demo", "--out", str(tmp_path / "other")]) == 2
    assert (tmp_path / "other" / "keep.txt").exists()
