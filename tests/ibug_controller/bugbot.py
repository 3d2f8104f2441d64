"""One zoo robot driven by hand (tests of ibug_controller.bugs): each tick() is one controller step on given
readings, with the true pose and heading chosen by the test."""

from __future__ import annotations

import numpy as np
from ibug_controller.bugs import common as c
from ibug_controller.bugs.policy import BugParams, BugPolicy
from test_ibug_state_machine import GOAL_BEARING0, Obs, wall_ahead  # noqa: F401 (re-exported)

START = (-5.5, -5.5)


def following(side: str = "left") -> np.ndarray:
    """Side 0.4 m and front ray 0.8 m on `side`: parallel to a wall there, nothing ahead."""
    prox = np.zeros(24)
    prox[1 if side == "left" else 3] = 0.4
    prox[23 if side == "left" else 4] = 0.8
    return prox


def wall_lost(side: str = "left") -> np.ndarray:
    """The side wall is still there, but the front ray on that side reads nothing (an outer corner)."""
    prox = following(side)
    prox[23 if side == "left" else 4] = 0.0
    return prox


class Bot:
    """A robot of one algorithm; `tick` feeds readings, range (cm), true pose and heading."""

    def __init__(
        self, algorithm: str, noise: np.ndarray | None = None, seed: int = 7, params: BugParams | None = None
    ):
        self.policy = BugPolicy(algorithm, noise=noise, seeds=[seed], params=params)
        self.state = self.policy.reset(1)
        self.yaw = 0.0

    def tick(
        self,
        prox: np.ndarray | None = None,
        range_cm: float = 1000.0,
        yaw: float | None = None,
        xy: tuple[float, float] = START,
    ) -> tuple[float, float]:
        if yaw is not None:
            self.yaw = yaw
        obs = Obs(
            proximity=(np.zeros(24) if prox is None else prox)[None, :],
            range_cm=np.array([range_cm]),
            bearing=np.array([GOAL_BEARING0 - self.yaw]),
            x=np.array([xy[0]]),
            y=np.array([xy[1]]),
            yaw=np.array([self.yaw]),
            collided=np.zeros(1, bool),
            done=np.zeros(1, bool),
        )
        self.state, _ = self.policy.act(self.state, obs)
        v, w = self.policy.last_twist[0]
        return float(v), float(w)

    @property
    def name(self) -> str:
        return self.state.states()[0]

    @property
    def follower(self) -> str:
        return self.state.follower_states()[0]

    @property
    def mem(self) -> np.ndarray:
        return self.state.memory[0]

    def odometry(self) -> tuple[float, float]:
        return float(self.mem[c.ODOM_X]), float(self.mem[c.ODOM_Y])

    def place(self, x: float, y: float) -> None:
        """Put the odometry estimate at (x, y) (a constructed case: the robot believes it is there)."""
        self.mem[c.ODOM_X] = x
        self.mem[c.ODOM_Y] = y


def facing_goal(algorithm: str, **kw) -> Bot:
    """A robot in FORWARD toward the goal (after its first rotation tick)."""
    bot = Bot(algorithm, **kw)
    bot.tick(yaw=0.0)
    assert bot.name == "ROTATE_TO_GOAL"
    bot.tick(yaw=GOAL_BEARING0)
    assert bot.name == "FORWARD", bot.name
    return bot


def hit_and_follow(bot: Bot, distance: float = 0.45, side: str = "left", ticks: int = 3) -> Bot:
    """A hit at `distance`, then `ticks` of wall following (the follower reaches FOLLOW, v = 1)."""
    bot.tick(prox=wall_ahead(distance))
    assert bot.name == "WALL_FOLLOWING"
    for _ in range(ticks):
        bot.tick(prox=following(side))
    return bot
