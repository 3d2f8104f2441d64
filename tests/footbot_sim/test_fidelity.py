"""The engine against the per-tick ARGoS logs (`neatnav fidelity`, `footbot_sim.fidelity`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from footbot_sim.fidelity import LogFormatError, Span, environment_index, read_argos_log
from neatnav.cli import main as neatnav

LOG_ROWS = {"debug0": 3000, "debug1": 1450, "debug2": 1476, "debug3": 2659, "debugtyner_0": 2941}


@pytest.fixture(scope="module")
def logs_dir(kim209_dir: Path) -> Path:
    """../shared/reference/argos-logs (beside datasets/kim209/envs); fails, never skips, when missing."""
    path = kim209_dir.parents[2] / "reference" / "argos-logs"
    if not (path / "debug0.txt").is_file():
        pytest.fail(f"required shared data is missing: {path}")
    return path


@pytest.fixture(scope="module")
def report(logs_dir: Path, kim209_dir: Path) -> dict[str, dict]:
    """`neatnav fidelity --json` over the five logs, by log name."""
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert neatnav(["fidelity", "--logs", str(logs_dir), "--envs", str(kim209_dir), "--json"]) == 0
    parsed = json.loads(out.getvalue())
    assert parsed["physics"] == "argos" and parsed["ahead_ticks"] == 50
    return {entry["log"]: entry for entry in parsed["logs"]}


def test_the_logs_parse_into_ticks_range_bearing_and_wheels(logs_dir: Path) -> None:
    log = read_argos_log(logs_dir / "debug0.txt")
    assert log.ticks == 3000 and log.proximity_m.shape == (3000, 12)
    # Row 1 (facts §3): range 0.995187 · 1350 cm, bearing +45° (R = 0.125), wheels 34.35 and 19.8094.
    assert log.range_cm[0] == pytest.approx(0.995187 * 1350)
    assert log.bearing[0] == pytest.approx(np.pi / 4)
    np.testing.assert_allclose(log.wheels_cm_s[0], [34.35, 19.8094])
    np.testing.assert_array_equal(log.commands()[0], [0.0, 0.0])  # tick 1 runs with zero speeds
    np.testing.assert_array_equal(log.commands()[1], log.wheels_cm_s[0])
    assert np.all(np.abs(log.bearing) <= np.pi)
    assert [environment_index(name) for name in ("debug0", "debug3", "debugtyner_0")] == [1, 4, 1]


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("1," * 32 + "\n" + "1," * 31 + "1\n", r":2: truncated row"),
        ("1," * 32 + "\n" + "1," * 30 + "\n", r":2: 30 columns, expected 32"),
        ("1," * 10 + "abc," + "1," * 21 + "\n", r":1: field 'abc' is not a number"),
        ("", r": no rows"),
        ("2," + "1," * 31 + "\n", r":1: column 1 \(bias\) is 2, expected 1"),
    ],
    ids=["truncated", "columns", "non-numeric", "empty", "bias"],
)
def test_bad_logs_raise_one_line_naming_file_and_line(
    tmp_path: Path, logs_dir: Path, text: str, problem: str, capsys
) -> None:
    path = tmp_path / "debug7.txt"
    path.write_text(text)
    with pytest.raises(LogFormatError, match=problem) as caught:
        read_argos_log(path)
    assert str(path) in str(caught.value) and "\n" not in str(caught.value)
    genome = logs_dir / "eval_winner_3_at_gen_175"
    assert neatnav(["fidelity", "--logs", str(path), "--genome", str(genome)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err


def test_spans_parse_and_reject_nonsense() -> None:
    assert Span.parse("debugtyner_0:2375:2525") == Span("debugtyner_0", 2375, 2525)
    for bad in ("debug0:10", "debug0:20:10", "debug0:a:b"):
        with pytest.raises(ValueError, match="NAME:FIRST:LAST"):
            Span.parse(bad)


@pytest.mark.parametrize("name", sorted(LOG_ROWS))
def test_open_loop_predictions_match_the_logs_to_print_precision(report: dict[str, dict], name: str) -> None:
    entry = report[name]
    assert entry["ticks"] == LOG_ROWS[name] and entry["free_ticks"] > 0.9 * entry["ticks"]
    # Print precision: about 5e-4 cm of range and 2.6e-6 rad of bearing.
    assert entry["one_step_range_rms_cm"] <= 0.002
    assert entry["one_step_bearing_rms_rad"] <= 1e-5
    assert entry["ahead_windows"] > 0.8 * entry["ticks"]
    assert entry["ahead_range_rms_cm"] <= 0.005


def test_the_long_wall_slide_is_predicted_to_a_millimetre(report: dict[str, dict]) -> None:
    (span,) = report["debugtyner_0"]["spans"]
    assert (span["first"], span["last"]) == (2375, 2525)
    assert span["position_error_cm"] <= 0.1


@pytest.mark.parametrize("name", ["debug0", "debug1", "debug2", "debug3"])
def test_the_logged_genome_follows_its_log_closed_loop(report: dict[str, dict], name: str) -> None:
    off = report[name]["closed_loop_off_tick"]
    assert off is None or off > 400  # within 1 mm of the log for at least 400 ticks
