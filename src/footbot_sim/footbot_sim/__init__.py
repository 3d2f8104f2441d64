"""footbot_sim: the Foot-bot simulator of neatnav (environments, A*, batched and pymunk engines).

Public names (imported on first use, so `import footbot_sim` stays cheap):

- environments: `load_environment(path)`, `generate_environment(seed, size_m=14)`, `empty_arena(size_m=10)`,
  `save_environment(env, path)`, `Environment`;
- the batched engine: `WorldBatch.from_environments(envs)`, `Engine(worlds, sensors, params)`,
  `EpisodeParams` (success radius in m, time limit in 0.1 s ticks, wheel clamp in cm/s), `Observation`;
- sensors: `SensorConfig` and the presets `EVOLVED_12`, `IBUG_24`, `RANGE_ONLY`;
- episodes: `run_episodes(worlds, sensors, params, policy, world_index)`, `EpisodeResults`, and the
  policy protocol `BatchedPolicy` (wheel speeds in cm/s) with `FunctionPolicy` (a numpy function),
  `ConstantPolicy`, `RandomWalkPolicy`.
"""

import os as _os

from footbot_sim.lazy_exports import lazy_exports as _lazy_exports

# numba's OpenMP threads otherwise spin-wait between kernel calls, which starves the other core.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

_EXPORTS = {
    "Environment": "footbot_sim.environment",
    "load_environment": "footbot_sim.environment",
    "save_environment": "footbot_sim.environment",
    "generate_environment": "footbot_sim.environment",
    "empty_arena": "footbot_sim.environment",
    "WorldBatch": "footbot_sim.world",
    "Engine": "footbot_sim.engine",
    "EpisodeParams": "footbot_sim.engine",
    "Observation": "footbot_sim.engine",
    "SensorConfig": "footbot_sim.sensors",
    "EVOLVED_12": "footbot_sim.sensors",
    "IBUG_24": "footbot_sim.sensors",
    "RANGE_ONLY": "footbot_sim.sensors",
    "run_episodes": "footbot_sim.episode",
    "EpisodeResults": "footbot_sim.episode",
    "BatchedPolicy": "footbot_sim.policy",
    "ConstantPolicy": "footbot_sim.policy",
    "FunctionPolicy": "footbot_sim.policy",
    "RandomWalkPolicy": "footbot_sim.policy",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS)
