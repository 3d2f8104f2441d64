"""The simulator node's lockstep state machine and its parameters, without ROS (footbot_sim.lockstep,
footbot_sim.simulator_config)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from footbot_sim.lockstep import FIRST_RESEND_S, LockstepGate
from footbot_sim.simulator_config import SimulatorParams, defaults, simulator_yaml


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _gate(**options: object) -> tuple[LockstepGate, FakeClock]:
    clock = FakeClock()
    return LockstepGate(True, clock=clock, **options), clock  # type: ignore[arg-type]


def test_without_a_recorder_every_command_steps_and_frames_resend_1_3_9_27_s() -> None:
    gate, clock = _gate()
    gate.frame_sent(episode=0, tick=0, done=False, recorder_present=False)
    assert gate.command() and gate.ack_due is None
    resends = []
    for _ in range(80):  # 40 s in 0.5 s steps (exact in binary; the node's timer runs every 0.2 s)
        clock.now += 0.5
        if gate.resend_due(done=False):
            resends.append(clock.now - 100.0)
    assert resends == [FIRST_RESEND_S, 3.0, 9.0, 27.0]
    gate.frame_sent(0, 1, done=True, recorder_present=False)
    clock.now += 5
    assert not gate.resend_due(done=True) and gate.resend_at == math.inf  # a finished episode is not resent


def test_a_command_waits_for_the_recorders_acknowledgement() -> None:
    gate, clock = _gate(wait_for_recorder=True)
    gate.frame_sent(0, 4, done=False, recorder_present=True)
    assert gate.ack_due == (0, 4)
    assert not gate.command()  # held: the recorder still writes tick 4
    assert gate.acknowledged(0, 3) == (False, False)  # an older tick acknowledges nothing
    assert gate.acknowledged(0, 4) == (True, False)  # now the held command steps
    assert gate.ack_due is None and not gate.step_waiting
    gate.frame_sent(0, 5, done=True, recorder_present=True)
    assert gate.ack_due is None  # a finished episode holds nothing back
    gate.frame_sent(1, 0, done=False, recorder_present=True)
    gate.new_episode()
    assert gate.ack_due is None and gate.command()


def test_a_recorder_that_leaves_or_stays_silent_is_given_up_until_it_acknowledges() -> None:
    gate, clock = _gate(wait_for_recorder=True, recorder_timeout_s=10.0)
    gate.frame_sent(0, 1, done=False, recorder_present=True)
    assert not gate.command()
    clock.now += 5
    assert gate.recorder_check(recorder_present=True) is None
    assert gate.recorder_check(recorder_present=False) == "the recorder left"
    clock.now += 6
    assert gate.recorder_check(recorder_present=True) == "silent for 11 s (recorder_timeout_s 10)"
    assert gate.give_up() and gate.recorder_lost  # the held step is taken
    gate.frame_sent(0, 2, done=False, recorder_present=True)
    assert gate.ack_due is None and gate.command()  # not waited for while lost
    assert gate.acknowledged(0, 2) == (False, True)  # it is back: waited for again
    gate.frame_sent(0, 3, done=False, recorder_present=True)
    assert gate.ack_due == (0, 3)


def test_real_time_waits_for_nothing_and_bad_timeouts_are_refused() -> None:
    gate = LockstepGate(False, wait_for_recorder=True)
    gate.frame_sent(0, 1, done=False, recorder_present=True)
    assert not gate.wait_for_recorder and gate.ack_due is None and not gate.resend_due(done=False)
    with pytest.raises(ValueError, match="'recorder_timeout_s': must be > 0"):
        LockstepGate(True, recorder_timeout_s=0.0)


def test_the_parameter_file_is_made_from_the_dataclass() -> None:
    committed = Path(__file__).resolve().parents[2] / "src" / "footbot_sim" / "config" / "simulator.yaml"
    assert committed.read_text() == simulator_yaml()
    assert defaults()["max_wheel_cm_s"] == 34.35 and list(defaults())[0] == "environment"
    values = {**defaults(), "seed": 7, "lockstep": False, "real_time_factor": 2}
    params = SimulatorParams.from_values(values.__getitem__)
    assert (params.seed, params.lockstep, params.check_rate()) == (7, False, 2.0)
    with pytest.raises(ValueError, match="'real_time_factor': must be > 0"):
        SimulatorParams(real_time_factor=-1.0).check_rate()
