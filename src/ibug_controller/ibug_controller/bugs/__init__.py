"""The bug-algorithm zoo of McGuire et al.'s comparative study (bug-zoo-facts): WF, Com, Com1, Bug2, Alg1,
Alg2, beside I-Bug 2, as batched policies over one shared wall follower (ibug_controller.wall_follower).

One module per algorithm (`wf`, `com`, `com1`, `bug2`, `alg1`, `alg2`, `ibug2`): Com, Com1, Bug2, Alg1 and
Alg2 are one state machine (`machine.tick`) set by each module's `RULES` row, WF and I-Bug 2 have their own
`tick`; all are built from the blocks of `common`. `policy.BugPolicy` runs any mix of them, each robot with
its own noise and seed, as one footbot_sim BatchedPolicy; `runner.run_bugs` runs the study's protocol
(noise-free and noise sweeps) on a list of mazes, `runner.run_range_noise` puts the same goal-distance noise
on any controller's range input (`range_noise.RangeNoisePolicy`). Public names are imported on first use:

- `BugPolicy(algorithms, noise=None, seeds=0, params=BugParams())`, `BugParams`, `ALGORITHMS`,
  `NOISE_KINDS`, `NOISE_APPLIES`, `robot_seed`;
- `NoiseSweep`, `parse_noise` (the `KIND:LEVELS` syntax), `run_bugs`, `BugRuns`, `run_range_noise`;
- `RangeNoisePolicy`.
"""

from footbot_sim.lazy_exports import lazy_exports as _lazy_exports

_EXPORTS = {
    "BugPolicy": "ibug_controller.bugs.policy",
    "BugParams": "ibug_controller.bugs.policy",
    "BugState": "ibug_controller.bugs.policy",
    "ALGORITHMS": "ibug_controller.bugs.policy",
    "NOISE_KINDS": "ibug_controller.bugs.policy",
    "NOISE_APPLIES": "ibug_controller.bugs.policy",
    "robot_seed": "ibug_controller.bugs.policy",
    "NoiseSweep": "ibug_controller.bugs.runner",
    "parse_noise": "ibug_controller.bugs.runner",
    "run_bugs": "ibug_controller.bugs.runner",
    "BugRuns": "ibug_controller.bugs.runner",
    "run_range_noise": "ibug_controller.bugs.runner",
    "RangeNoisePolicy": "ibug_controller.bugs.range_noise",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS)
