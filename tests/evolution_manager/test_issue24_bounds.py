"""Issue 24, bounded numbers and untrusted callers without ROS: the service request checks
(evaluation.requests), work items from the network, command-line bounds, the Gym env, command messages.
Each test failed before its fix."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest
from evolution_manager.evaluation.requests import RequestError, check_evaluate, check_start_run
from evolution_manager.evaluation.work import encode_work, run_work
from evolution_manager.experiment import bounds
from evolution_manager.experiment.tasks import make_task
from evolution_manager.ros.protocol import decode_message
from footbot_sim.ros_msgs import MessageError, twist_to_wheels, wheel_speeds_from_data
from neatnav import argtypes
from neatnav.cli import main

SECRET = "SECRET-CONTENT-LINE 1 2 3"


def _evaluate(genomes: list[str], root: str = "", **fields: object) -> object:
    values = {"experiment": "bearing", "seed": 2, "generation": 3, "trials": 1, "time_limit_s": 10.0}
    values.update(fields)
    return check_evaluate(genomes, genome_root=root, **values)  # type: ignore[arg-type]


# ---- the manager's evaluate: no file-content oracle, every number bounded ----------------------------------
def test_genome_paths_are_refused_without_a_root_and_nothing_is_read(tmp_path: Path) -> None:
    secret = tmp_path / "secret"
    secret.write_text(SECRET + "\n")
    with pytest.raises(RequestError, match="genome paths are refused") as info:
        _evaluate([str(secret)])
    assert "SECRET" not in str(info.value)


def test_genome_paths_outside_the_root_and_bad_files_inside_never_echo(tmp_path: Path) -> None:
    root = tmp_path / "root"
    root.mkdir()
    (root / "bad").write_text(SECRET + "\n")
    outside = tmp_path / "outside"
    outside.write_text(SECRET + "\n")
    (root / "link").symlink_to(outside)
    for entry in (str(outside), "../outside", "link", "/etc/passwd", "bad", str(root / "bad")):
        with pytest.raises(RequestError) as info:
            _evaluate([entry], str(root))
        assert "SECRET" not in str(info.value) and "root:" not in str(info.value), entry


def test_genomes_as_content_and_under_the_root_are_accepted(genomes_dir: Path) -> None:
    text = (genomes_dir / "bearing_neat_gru" / "g1").read_text()
    asked = _evaluate([text, "bearing_neat_gru/g2"], str(genomes_dir))
    assert len(asked.genomes) == 2 and asked.time_limit_s == 10.0  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_limit_s", math.inf),
        ("time_limit_s", 1e300),
        ("time_limit_s", math.nan),
        ("time_limit_s", -1.0),
        ("seed", -3),
        ("seed", 2**40),
        ("trials", 10**6),
        ("generation", 2**31),
        ("experiment", "../../x"),
    ],
)
def test_evaluate_numbers_out_of_range_are_refused(genomes_dir: Path, field: str, value: object) -> None:
    text = (genomes_dir / "bearing_neat_gru" / "g1").read_text()
    with pytest.raises(RequestError, match=field):
        _evaluate([text], **{field: value})


@pytest.mark.parametrize(
    ("run_dir", "args", "pattern"),
    [
        ("/tmp/x", [], "relative path"),
        ("../x", [], "relative path"),
        ("a/../../x", [], "relative path"),
        ("ok", ["--out", "/tmp/y"], "not an allowed"),
        ("ok", ["--ou", "/tmp/y"], "not an allowed"),
        ("ok", ["--out=/tmp/y"], "not an allowed"),
        ("ok", ["--resume", "x"], "not an allowed"),
        ("ok", ["--config", "/etc/passwd"], "--config needs"),
        ("ok", ["--test-envs", "/etc"], "--test-envs needs"),
        ("ok", ["--backend", "ray"], "--backend needs"),
        ("ok", ["--ray-address", "10.0.0.1:6379"], "not an allowed"),
        ("ok", ["--seed", "--out"], "--seed needs"),
    ],
)
def test_start_run_stays_under_the_runs_root(
    tmp_path: Path, run_dir: str, args: list[str], pattern: str
) -> None:
    with pytest.raises(RequestError, match=pattern):
        check_start_run(run_dir, args, str(tmp_path))


def test_start_run_without_a_root_is_refused_and_good_requests_pass(tmp_path: Path) -> None:
    with pytest.raises(RequestError, match="runs_root"):
        check_start_run("ok", [], "")
    target, args = check_start_run("camp/seed_1", ["--seed", "1", "--quiet"], str(tmp_path))
    assert target == tmp_path.resolve() / "camp" / "seed_1" and args == ["--seed=1", "--quiet"]


# ---- work items from the network --------------------------------------------------------------------------
def _work(genomes_dir: Path) -> dict[str, object]:
    from neatgru_controller.formats import load_genome

    task = make_task("bearing", seed=4, n_trials=1, time_limit_s=1.0)
    genome = load_genome(genomes_dir / "bearing_neat_gru" / "g1")
    return json.loads(json.dumps(encode_work(task, 3, [genome])))


@pytest.mark.parametrize(
    ("where", "key", "value"),
    [
        ("options", "time_limit_ticks", 1e300),
        ("options", "time_limit_ticks", 10**12),
        ("options", "success_radius_m", -1.0),
        ("task", "time_limit_ticks", 1e300),
        ("task", "n_trials", 10**9),
        ("task", "seed", -1),
        ("trials", "generation", 1e300),
    ],
)
def test_untrusted_work_items_are_bounded(genomes_dir: Path, where: str, key: str, value: object) -> None:
    request = _work(genomes_dir)
    request[where][key] = value  # type: ignore[index]
    with pytest.raises(ValueError, match=key):
        run_work(request, trusted=False)


def test_untrusted_work_items_name_only_neatnav_tasks(genomes_dir: Path) -> None:
    request = _work(genomes_dir)
    request["task_class"] = "antigravity:Task"
    with pytest.raises(ValueError, match="task_class"):
        run_work(request, trusted=False)


def test_worker_messages_nested_too_deeply_are_a_value_error() -> None:
    with pytest.raises(ValueError, match="not acceptable JSON"):
        decode_message("[" * 100_000, ("batch",), "work")
    with pytest.raises(ValueError, match="not acceptable JSON"):
        decode_message('{"batch": ' + "9" * 5000 + "}", ("batch",), "work")


# ---- the command line -----------------------------------------------------------------------------------
def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], pattern: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    assert err and pattern in err[-1], err


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (
            ["evolve", "--time-limit-s", "1e300"],
            "argument --time-limit-s: must be a finite number in (0, 3600]",
        ),
        (["evaluate", "--time-limit-s", "1e300", "--genome", "g", "--out", "o"], "--time-limit-s: must be"),
        (["campaign", "--experiment", "bearing", "--out", "c", "--time-limit-s", "1e300"], "--time-limit-s"),
        (["launch", "--env", "e", "--controller", "ibug", "--timeout", "0"], "argument --timeout: must be"),
        (["launch", "--env", "e", "--controller", "ibug", "--timeout", "-5"], "argument --timeout: must be"),
        (["launch", "--env", "e", "--controller", "ibug", "--timeout", "nan"], "argument --timeout: must be"),
        (
            ["launch", "--env", "e", "--controller", "ibug", "--domain-id", "999"],
            "--domain-id: must be an integer in 0..232",
        ),
        (
            ["launch", "--env", "e", "--controller", "ibug", "--domain-id", "-3"],
            "--domain-id: must be an integer in 0..232",
        ),
        (
            ["replay", "b.mcap", "--publish", "--domain-id", "233"],
            "--domain-id: must be an integer in 0..232",
        ),
    ],
)
def test_numbers_without_bounds_are_one_line_errors(
    argv: list[str], pattern: str, capsys: pytest.CaptureFixture[str]
) -> None:
    _one_line_error(capsys, argv, pattern)


def test_methods_with_an_empty_item_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["campaign", "--experiment", "bearing", "--methods", "neat-gru,", "--out", str(tmp_path / "c")]
    _one_line_error(capsys, argv, "--methods: empty method name")
    assert not (tmp_path / "c").exists()


def test_non_utf8_test_envs_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    envs = os.fsdecode(os.fsencode(tmp_path) + b"/envs_\xff")
    os.mkdir(envs)
    argv = [
        "evolve",
        "--experiment",
        "bearing",
        "--method",
        "neat",
        "--seed",
        "1",
        "--out",
        str(tmp_path / "r"),
    ]
    _one_line_error(capsys, [*argv, "--test-envs", envs], "--test-envs: the path")


def test_record_never_overwrites_an_existing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    precious = tmp_path / "thesis.tex"
    precious.write_text("years of work")
    argv = ["launch", "--env", "e.png", "--controller", "ibug", "--record", str(precious)]
    _one_line_error(capsys, argv, "--record: ")
    assert precious.read_text() == "years of work"


def test_the_cli_bound_is_the_library_bound() -> None:
    assert argtypes.MAX_TIME_LIMIT_S == bounds.MAX_TIME_LIMIT_S
    assert round(bounds.MAX_TIME_LIMIT_S * 10) == bounds.MAX_TIME_LIMIT_TICKS


# ---- the Gym env and the simulator's command messages ----------------------------------------------------
def test_gym_refuses_complex_actions_and_huge_limits() -> None:
    import evolution_manager.gym  # noqa: F401  (registers the ids)
    import gymnasium

    env = gymnasium.make("neatnav/FootbotMaze-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="complex"):
        env.step(np.array([0.5 + 1j, 0.5]))
    with pytest.raises(ValueError, match="time_limit_s"):
        gymnasium.make("neatnav/FootbotMaze-v0", time_limit_s=1e300)


@pytest.mark.parametrize("data", [[1e6, 5e5], [1e30, 0.0], [-1001.0, 0.0]])
def test_wheel_commands_beyond_the_range_are_refused(data: list[float]) -> None:
    with pytest.raises(MessageError, match="within"):
        wheel_speeds_from_data(data)


@pytest.mark.parametrize(("linear", "angular"), [(1e308, 0.0), (0.0, 1e308), (11.0, 0.0)])
def test_twists_beyond_the_range_are_refused(linear: float, angular: float) -> None:
    with pytest.raises(MessageError, match="within"):
        twist_to_wheels(linear, angular, None)
    assert np.isfinite(twist_to_wheels(0.1, 0.5, None)).all()


def test_replay_refuses_bad_topic_names_and_types() -> None:
    from evolution_manager.ros.bag_player import check_topic, message_class

    with pytest.raises(ValueError, match="not a valid ROS topic name"):
        check_topic("/bad topic!")
    with pytest.raises(ValueError, match="PACKAGE/msg/NAME"):
        message_class("os/system")
    assert check_topic("/bot0/odom") == "/bot0/odom"


@pytest.mark.parametrize("physics", ["argos", "kinematic"])
@pytest.mark.parametrize("speed", [1e6, 1e30, 1e300])
def test_the_unclamped_engine_returns_from_a_step_whatever_the_wheel_speed(
    physics: str, speed: float, kim209_dir: Path
) -> None:
    """Before: without the wheel clamp (I-Bug's settings) a step with 1e6 cm/s (ARGoS physics) or 1e30
    (kinematic) never returned. Now every loop of the kernels is bounded: the step returns, stays finite."""
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.sensors import IBUG_24
    from footbot_sim.world import WorldBatch

    from footbot_sim import engine

    worlds = WorldBatch.from_environments([load_environment(kim209_dir / "rand_env_2.png")])
    params = EpisodeParams(max_wheel_cm_s=None, physics=physics)
    state, _ = engine.reset(worlds, IBUG_24, np.zeros(1, dtype=np.int32))
    started = time.monotonic()
    for _ in range(3):
        state, obs = engine.step(worlds, IBUG_24, params, state, np.array([[speed, speed / 2]]))
    assert time.monotonic() - started < 30.0  # milliseconds once compiled (numba's cache)
    assert np.isfinite([state.x[0], state.y[0], state.yaw[0]]).all()
    assert np.isfinite(obs.proximity).all()


def test_the_makefile_fixes_no_domain_id() -> None:
    """Before: the Makefile exported ROS_DOMAIN_ID ?= 57, so two launches started through make shared a
    domain. Now make leaves it unset (each launch derives its own from its pid:
    ros.processes.default_domain_id) and still exports LOCALHOST discovery."""
    import shutil
    import subprocess

    make = shutil.which("make")
    assert make is not None, "make is needed to read the Makefile's exports"
    repo = Path(__file__).resolve().parents[2]
    env = {key: value for key, value in os.environ.items() if key != "ROS_DOMAIN_ID"}
    rule = 'print-ros-env: ; @echo "[$(ROS_DOMAIN_ID)] [$(ROS_AUTOMATIC_DISCOVERY_RANGE)]"'
    out = subprocess.run(
        [make, "-s", "--no-print-directory", "-C", str(repo), "--eval", rule, "print-ros-env"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.split() == ["[]", "[LOCALHOST]"], out.stdout
