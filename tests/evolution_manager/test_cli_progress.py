"""`neatnav campaign`'s progress line: an ETA from the runs' logged generation times before the campaign's
own generation rate can be measured (which, for long runs, used to leave "ETA ?" until a run ended)."""

from __future__ import annotations

import math
from pathlib import Path

from evolution_manager.run.progress import CampaignProgress, estimated_seconds_left, generation_seconds


def _log(run: Path, seconds: list[float], cut: bool = True) -> None:
    rows = "".join(f"{g},0.5,{s}\n" for g, s in enumerate(seconds, start=1))
    (run / "generations.csv").write_text("generation,best,generation_s\n" + rows + ("9,0.5,1" if cut else ""))


def test_eta_comes_from_generation_times_until_the_rate_is_measured(tmp_path: Path) -> None:
    runs = [
        tmp_path / "neat" / "seed_001",
        tmp_path / "neat-gru" / "seed_001",
        tmp_path / "neat" / "seed_002",
    ]
    for run in runs:
        run.mkdir(parents=True)
    first, second, third = (str(r) for r in runs)
    now = [0.0]
    progress = CampaignProgress({first: 10, second: 10, third: 10}, tmp_path, clock=lambda: now[0])
    assert progress.line([first, second], set()).endswith(", 1 left, ETA ?")  # nothing logged yet
    # first: 3 generations (the first one compiles: 30 s, then 10 s); second: one of 12 s; third waits.
    _log(runs[0], [30.0, 10.0, 10.0])
    _log(runs[1], [12.0])
    assert generation_seconds(runs[0]) == [30.0, 10.0, 10.0]  # the cut last line is not read
    # medians 10 s and 12 s, the waiting run at their median 11 s: (7 x 10 + 9 x 12 + 10 x 11) / 2 jobs
    now[0] = 50.0
    assert progress.line([first, second], set()) == (
        "campaign 0/3 done, 2 running (neat/seed_001 gen 3/10, neat-gru/seed_001 gen 1/10), 1 left, "
        "ETA ~2m24s"
    )
    # once every running job has a generation of this session and more follow, the measured rate decides
    _log(runs[0], [30.0, 10.0, 10.0, 10.0, 10.0])
    _log(runs[1], [12.0, 12.0, 12.0])
    now[0] = 70.0  # 4 more generations in 20 s since the reference at 50 s: 22 left -> 110 s
    assert progress.line([first, second], set()).endswith("ETA 1m50s")


def test_estimate_needs_a_logged_time_and_shares_the_work_among_the_jobs() -> None:
    assert math.isnan(estimated_seconds_left({"a": 5}, {"a": []}, jobs=1))
    assert estimated_seconds_left({"a": 4, "b": 6}, {"a": [2.0, 3.0, 2.0]}, jobs=2) == (4 * 2.0 + 6 * 2.0) / 2
    assert estimated_seconds_left({"a": 4}, {"a": [5.0]}, jobs=0) == 20.0  # no job running: one
