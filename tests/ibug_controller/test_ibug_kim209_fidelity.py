"""The paper's I-Bug experiment end to end (`neatnav ibug` on the 209 kim environments) against the
fidelity targets of the issue, at the margins this implementation actually reaches (measured with the ARGoS
drive: success 95.2 %, mean 2.425, median 1.747, per-environment success agreement 94.3 %)."""

from __future__ import annotations

import json

import pytest
from footbot_sim.experiment import read_per_env_csv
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
    assert summary["traj_astar_median"] == pytest.approx(PAPER_TRAJ_ASTAR_MEDIAN, rel=0.05)  # issue: 10 %
    assert fidelity["success_agreement"] >= 0.94  # issue: 90 %
    assert fidelity["ratio_spearman"] >= 0.75  # per-environment ratios rank like the original's
    assert fidelity["ratio_rel_diff_median_abs"] <= 0.06
