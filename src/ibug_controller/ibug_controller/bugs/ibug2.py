"""I-Bug 2 in the zoo (bug-zoo-facts A9, ibug-facts §4): `ibug_controller.ibug.ibug_tick` itself, run on the
zoo's memory (whose first columns are I-Bug's layout), with the zoo's noise draws fed to its hooks. Noise
free it is `IBugPolicy` bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ibug_controller import ibug as ib
from ibug_controller.bugs import common as c


@njit(cache=True)
def tick(
    mem: np.ndarray,
    fol: np.ndarray,
    i: int,
    prox: np.ndarray,
    range_cm: float,
    bearing: float,
    psi: float,
    angles: np.ndarray,
    cfg: np.ndarray,
    noise: np.ndarray,
    seed: np.uint64,
) -> tuple[float, float]:
    """One I-Bug 2 tick of robot i -> (v, w) in twist units."""
    odo, rho_dev = c.noise_devs(mem, i, noise, seed)
    following = mem[i, c.STATE] == c.WALL_FOLLOWING
    v, w = ib.ibug_tick(
        mem,
        fol,
        i,
        prox,
        range_cm,
        bearing,
        psi,
        angles,
        cfg[c.CFG_D],
        cfg[c.CFG_D_WF],
        cfg[c.CFG_C90],
        odo,
        rho_dev,
    )
    if following and mem[i, c.STATE] == c.ROTATE_TO_GOAL:  # a leave (ibug_tick reset the follower)
        mem[i, c.LEAVES] += 1.0
        c.follower_was_reset(cfg)
    return v, w
