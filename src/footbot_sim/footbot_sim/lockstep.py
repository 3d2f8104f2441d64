"""The simulator node's lockstep state machine, without ROS: when to step, when to resend, when to give up.

In lockstep the simulator steps once per command. With a recorder (`wait_for_recorder`), the frame of a
tick must also be acknowledged before the next step: a command that comes while the acknowledgement is
owed is held (`command()` returns False) and the step happens when the acknowledgement arrives
(`acknowledged()` returns True). A recorder that leaves, or stays silent for `recorder_timeout_s`, is
given up on (`recorder_check()` names why; the held step is then taken) until it acknowledges again. A
frame still awaited (by the command or the acknowledgement) is resent 1, 3, 9, 27 s after it went out
(`resend_due()`). The node (footbot_sim.nodes.simulator_node) asks the gate and does the ROS side.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

FIRST_RESEND_S = 1.0  # a frame not answered (or not acknowledged) is resent after 1 s, then 3, 9, 27 s


@dataclass
class LockstepGate:
    """What the lockstep simulator owes and awaits (see the module docstring); times from `clock` in s."""

    lockstep: bool
    wait_for_recorder: bool = False  # lockstep only: real time keeps its pace whatever listens
    recorder_timeout_s: float = 60.0
    clock: Callable[[], float] = time.monotonic
    ack_due: tuple[int, int] | None = None  # (episode, tick) the recorder has yet to acknowledge
    step_waiting: bool = False  # a command came while the acknowledgement was owed
    recorder_lost: bool = False  # given up on: not waited for until it acknowledges again
    frame_since: float = 0.0  # when the current frame went out
    resend_at: float = field(default=math.inf)  # when to resend it while it is still awaited

    def __post_init__(self) -> None:
        self.wait_for_recorder = self.lockstep and self.wait_for_recorder
        if not (math.isfinite(self.recorder_timeout_s) and self.recorder_timeout_s > 0):
            raise ValueError(f"parameter 'recorder_timeout_s': must be > 0, got {self.recorder_timeout_s}")

    def new_episode(self) -> None:
        """A reset: what was owed for the old episode is moot."""
        self.ack_due, self.step_waiting = None, False

    def frame_sent(self, episode: int, tick: int, done: bool, recorder_present: bool) -> None:
        """A frame went out: start its resend schedule, and owe its acknowledgement (a recorder listening,
        the episode not finished: a finished episode steps no further, so nothing is held back)."""
        if self.lockstep:
            self.frame_since = self.clock()
            self.resend_at = self.frame_since + FIRST_RESEND_S
        if not done and self.wait_for_recorder and not self.recorder_lost and recorder_present:
            self.ack_due = (episode, tick)

    def command(self) -> bool:
        """A command arrived (lockstep): True = step now; False = held until the acknowledgement."""
        if self.ack_due is not None:
            self.step_waiting = True
            return False
        return True

    def acknowledged(self, episode: int, tick: int) -> tuple[bool, bool]:
        """The recorder acknowledged (episode, tick): (step now, waiting for it resumed)."""
        resumed = self.recorder_lost
        self.recorder_lost = False
        if self.ack_due is not None and (episode, tick) >= self.ack_due:
            self.ack_due = None
            return self.take_held_step(), resumed
        return False, resumed

    def recorder_check(self, recorder_present: bool) -> str | None:
        """Timer side of an owed acknowledgement: why the recorder is given up on, or None (still waited
        for, or nothing owed). After a reason, `ack_due` still names the tick (for the warning) until
        `give_up()`."""
        if self.ack_due is None:
            return None
        waited = self.clock() - self.frame_since
        if not recorder_present:
            return "the recorder left"
        if waited > self.recorder_timeout_s:
            return f"silent for {waited:.0f} s (recorder_timeout_s {self.recorder_timeout_s:g})"
        return None

    def give_up(self) -> bool:
        """Stop waiting for the recorder (until it acknowledges again); True = take the held step now."""
        self.ack_due, self.recorder_lost = None, True
        return self.take_held_step()

    def take_held_step(self) -> bool:
        """True (once) when a command was held: the caller steps."""
        held, self.step_waiting = self.step_waiting, False
        return held

    def resend_due(self, done: bool) -> bool:
        """Timer: True when the awaited frame is to be sent again (the next resend is then planned at
        twice its age); a finished episode is never resent."""
        if not self.lockstep:
            return False
        now = self.clock()
        if now < self.resend_at:
            return False
        if done:
            self.resend_at = math.inf
            return False
        self.resend_at = now + 2.0 * (now - self.frame_since)
        return True
