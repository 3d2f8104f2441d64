"""ibug_controller: the I-Bug 2 baseline of neatnav as a batched policy, and its reusable wall follower.

Public names (imported on first use; the policy compiles numba kernels):

- `IBugPolicy(sensors=IBUG_24, params=IBugParams())`: a `footbot_sim.BatchedPolicy` returning wheel
  speeds in cm/s; it carries `episode_settings` (no wheel clamp), so `run_episodes` runs it as the
  original bridge does;
- `IBugParams` (hit distance and wall-follower distances in m), `IBugState` (per-robot memory);
- `WallFollower`, `WallFollowerParams`: the wall follower alone;
- `run_ibug(envs, out_dir, success_radius_m=..., time_limit_ticks=...)`: I-Bug on a list of environments,
  writing the experiment files (summary.json, per_env.csv, trajectories/, grid.png).

The bug-algorithm zoo of McGuire et al.'s study (WF, Com, Com1, Bug2, Alg1, Alg2 beside I-Bug 2, with its
noise models) is the subpackage `ibug_controller.bugs` (`BugPolicy`, `run_bugs`; `neatnav bugs`).
"""

import os as _os

from footbot_sim.lazy_exports import lazy_exports as _lazy_exports

# numba's OpenMP threads otherwise spin-wait between kernel calls, which starves the other core.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

_EXPORTS = {
    "IBugPolicy": "ibug_controller.ibug",
    "IBugParams": "ibug_controller.ibug",
    "IBugState": "ibug_controller.ibug",
    "WallFollower": "ibug_controller.wall_follower",
    "WallFollowerParams": "ibug_controller.wall_follower",
    "run_ibug": "ibug_controller.runner",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS)
