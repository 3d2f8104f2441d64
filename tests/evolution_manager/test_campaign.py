"""Campaigns: every (method, seed) run on a process pool; re-running skips, resumes and refuses."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest
from evolution_manager.run.campaign import make_spec, run_campaign
from evolution_manager.run.csvlog import read_rows


def _spec(runs: int = 2):
    return make_spec(
        "no-bearing",
        ["neat", "neat-gru"],
        runs,
        1,
        generations=3,
        population=8,
        time_limit_s=10.0,
        checkpoint_every=1,
    )


def test_campaign_runs_resumes_and_refuses_another(tmp_path: Path) -> None:
    log = io.StringIO()
    status = run_campaign(_spec(), tmp_path, jobs=2, progress=log)
    assert sorted(Path(d).relative_to(tmp_path).as_posix() for d in status) == [
        "neat-gru/seed_001",
        "neat-gru/seed_002",
        "neat/seed_001",
        "neat/seed_002",
    ]
    assert set(status.values()) == {"finished"}
    reference = read_rows(tmp_path / "neat-gru" / "seed_002" / "generations.csv")
    # Simulate a killed run: drop its end and last checkpoint; the next campaign call resumes it.
    run_dir = tmp_path / "neat-gru" / "seed_002"
    (run_dir / "DONE").unlink()
    lines = (run_dir / "generations.csv").read_text().splitlines(keepends=True)
    (run_dir / "generations.csv").write_text("".join(lines[:3]))
    for name in ("gen_000003.json",):
        (run_dir / "checkpoints" / name).unlink()
    shutil.rmtree(tmp_path / "neat" / "seed_001")
    status = run_campaign(_spec(), tmp_path, jobs=2, progress=log)
    assert status[str(run_dir)] == "resumed and finished"
    assert status[str(tmp_path / "neat" / "seed_001")] == "finished"
    assert status[str(tmp_path / "neat" / "seed_002")] == "already done"
    fitness = ("generation", "best", "mean", "species")
    again = read_rows(run_dir / "generations.csv")
    assert [[r[c] for c in fitness] for r in again] == [[r[c] for c in fitness] for r in reference]
    # more runs extend the campaign (test_extend.py); anything else is another campaign
    with pytest.raises(ValueError, match="another campaign"):
        run_campaign(make_spec("bearing", ["neat", "neat-gru"], 2, 1, generations=3), tmp_path, progress=log)


def test_campaign_cli_rejects_unknown_method(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from neatnav.cli import main

    assert (
        main(["campaign", "--experiment", "bearing", "--methods", "neat,hyperneat", "--out", str(tmp_path)])
        == 2
    )
    assert "unknown method(s) ['hyperneat']" in capsys.readouterr().err
    assert not (tmp_path / "campaign.toml").exists()
