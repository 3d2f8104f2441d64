"""Gymnasium environments backed by footbot_sim's batched engine (importing this module registers them).

    import gymnasium
    import evolution_manager.gym  # registers the ids below

    env = gymnasium.make("neatnav/FootbotMaze-v0", maze="maze.png")
    envs = gymnasium.make_vec(
        "neatnav/FootbotMaze-v0", num_envs=1000, vectorization_mode="vector_entry_point"
    )

- `neatnav/FootbotMaze-v0`: the bearing task (goal range and bearing, 12 proximity rays of 0.1 m);
- `neatnav/FootbotArena-v0`: the no-bearing task (goal range only, the empty 10 m arena).
Observation, action, reward and episode end are documented in `evolution_manager.gym.core` and
docs/guide.md. The single environments render `render_mode="rgb_array"` (`gym.render`; so
`gymnasium.wrappers.RecordVideo` records them). Gymnasium 1.x loads no plugin entry points, so
registration happens on this import (or on `import neatnav`).
"""

from gymnasium.envs.registration import register, registry

ENV_IDS = ("neatnav/FootbotMaze-v0", "neatnav/FootbotArena-v0")

for _env_id, _name in zip(ENV_IDS, ("FootbotMaze", "FootbotArena"), strict=True):
    if _env_id not in registry:  # importing twice (or reloading) must not warn about re-registration
        register(
            id=_env_id,
            entry_point=f"evolution_manager.gym.envs:{_name}Env",
            vector_entry_point=f"evolution_manager.gym.envs:{_name}VectorEnv",
        )
