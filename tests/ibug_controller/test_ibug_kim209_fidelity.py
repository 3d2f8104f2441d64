"""The paper's I-Bug experiment end to end (`neatnav ibug` on the 209 kim environments) against the
fidelity targets of the issue, at the margins this implementation actually reaches (measured with the ARGoS
drive and the I-Bug build's 0.4 m walls: success 93.3 %, mean 2.453, median 1.792, per-environment success
agreement 96.2 %; with the kim maps' own 0.2 m walls: 95.2 %, 2.425, 1.747 and 94.3 %)."""

from __future__ import annotations

import json

import pytest
from footbot_sim.experiment_io import read_per_env_csv
from ibug_controller.fidelity import (
    PAPER_SUCCESS_RATE,
    PAPER_TRAJ_ASTAR_MEAN,
    PAPER_TRAJ_ASTAR_MEDIAN,
    compare,
    read_ratios,
)
from neatnav.cli import main


@pytest.mark.slow
def test_kim209_reproduces_the_paper(kim209_dir, tmp_path, capsys) -> None:
    out = tmp_path / "ibug209"
    assert main(["ibug", "--envs", str(kim209_dir), "--out", str(out), "--quiet", "--no-render"]) == 0
    assert "wall time" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    rows = read_per_env_csv(out / "per_env.csv")
    assert summary["n"] == len(rows) == 209
    assert len(list((out / "trajectories").glob("*.csv"))) == 209
    ratios_file = kim209_dir.parent / "ibug_ratios.txt"  # beside envs/ in ../shared; must be present
    fidelity = compare(rows, read_ratios(ratios_file))

    assert abs(summary["success_rate"] - PAPER_SUCCESS_RATE) <= 0.02  # issue: within 2 points
    assert summary["traj_astar_mean"] == pytest.approx(PAPER_TRAJ_ASTAR_MEAN, rel=0.04)  # issue: 10 %
    assert summary["traj_astar_median"] == pytest.approx(PAPER_TRAJ_ASTAR_MEDIAN, rel=0.07)  # issue: 10 %
    assert fidelity["success_agreement"] >= 0.95  # issue 9: >= 95 %
    assert fidelity["ratio_spearman"] >= 0.80  # per-environment ratios rank like the original's (0.865)
    assert fidelity["ratio_rel_diff_median_abs"] <= 0.04  # (0.020)
