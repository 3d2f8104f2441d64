"""The zoo's goal-distance noise on any controller's range input (issue 21, beyond the study).

`RangeNoisePolicy(inner, sigma_m, seeds)` wraps a footbot_sim BatchedPolicy: before each `act`, robot k's
`obs.range_cm` gets sigma_m[k] * z metres added, z drawn exactly as Com1/Alg2 draw their distance noise
(`common.normal(seed, tick, STREAM_DISTANCE)`, unclipped: the bug code perturbs its d the same way), so an
evolved controller and a bug with the same seed read the same error sequence. sigma 0 leaves the
observation untouched, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from ibug_controller.bugs import common as c


class RangeNoisePolicy:
    """`inner` with Gaussian noise (sigma_m[k] m, per robot and tick) on the goal range it observes."""

    def __init__(self, inner: Any, sigma_m: Sequence[float] | np.ndarray, seeds: Sequence[int]) -> None:
        self.inner = inner
        self.sigma_cm = 100.0 * np.asarray(sigma_m, dtype=np.float64)
        self.seeds = np.array([int(s) & ((1 << 64) - 1) for s in seeds], dtype=np.uint64)
        if self.sigma_cm.shape != self.seeds.shape or self.sigma_cm.ndim != 1:
            raise ValueError(f"RangeNoisePolicy: {self.sigma_cm.size} sigmas for {self.seeds.size} seeds")
        if not (np.all(np.isfinite(self.sigma_cm)) and np.all(self.sigma_cm >= 0.0)):
            raise ValueError("RangeNoisePolicy: every sigma must be a finite number >= 0")
        settings = getattr(inner, "episode_settings", {})
        self.episode_settings: Mapping[str, Any] = MappingProxyType(dict(settings))
        self._tick = 0.0
        self._draws = np.zeros(self.seeds.shape[0])

    def reset(self, n: int) -> Any:
        """A new episode of the inner policy (the draws restart at tick 1)."""
        if n != self.seeds.shape[0]:
            raise ValueError(f"RangeNoisePolicy: built for {self.seeds.shape[0]} robots, reset asked for {n}")
        self._tick = 0.0
        return self.inner.reset(n)

    def act(self, pstate: Any, obs: Any) -> tuple[Any, np.ndarray]:
        """The inner policy's act on the observation with the noisy range."""
        self._tick += 1.0
        c.normal_batch(self.seeds, self._tick, c.STREAM_DISTANCE, self._draws)
        noisy = np.asarray(obs.range_cm, dtype=np.float64) + self.sigma_cm * self._draws
        return self.inner.act(pstate, obs._replace(range_cm=noisy))
