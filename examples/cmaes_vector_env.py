"""A second optimiser beside NEAT: CMA-ES (the `cma` package) on a fixed-topology policy, through the
batched Gymnasium vector environment, then compared with I-Bug 2 on test mazes.

    .venv/bin/python examples/cmaes_vector_env.py [--generations 40] [--train-mazes 8] [--test-mazes 50]

The policy is one tanh hidden layer from the 16 controller inputs (the observation of
`neatnav/FootbotMaze-v0`) to the two normalised wheel speeds. Each CMA-ES generation runs every candidate
on the same `--train-mazes` fresh generated mazes, one robot per (candidate, maze), all robots in one vector
environment; a candidate's fitness is the mean return of its episodes (the paper's fitness at the goal plus
a small progress reward). The best candidate and I-Bug 2 then run on the test mazes (kim209 from ../shared
when present, else generated ones) with the paper's test protocol: 1 m goal radius, 300 s.
"""

from __future__ import annotations

import argparse

import numpy as np

N_INPUTS = 16  # bias, goal range, bearing right/left, 12 proximity rays
TICKS_PER_S = 10


def n_parameters(hidden: int) -> int:
    """Weights and biases of the 16 -> hidden -> 2 network."""
    return hidden * (N_INPUTS + 1) + 2 * (hidden + 1)


def actions(params: np.ndarray, obs: np.ndarray, hidden: int) -> np.ndarray:
    """Wheel commands in [-1, 1], float64 [R, 2], of robot r running parameter vector params[r]."""
    robots = params.shape[0]
    first = hidden * N_INPUTS
    w1 = params[:, :first].reshape(robots, hidden, N_INPUTS)
    b1 = params[:, first : first + hidden]
    w2 = params[:, first + hidden : first + hidden + 2 * hidden].reshape(robots, 2, hidden)
    b2 = params[:, first + 3 * hidden :]
    h = np.tanh(np.einsum("rhi,ri->rh", w1, obs) + b1)
    return np.tanh(np.einsum("roh,rh->ro", w2, h) + b2)


def run_once(envs, params: np.ndarray, maze_index: np.ndarray, hidden: int) -> dict[str, np.ndarray]:
    """One episode per robot (robot r: parameters params[r], maze maze_index[r]); returns per robot."""
    robots = params.shape[0]
    obs, _ = envs.reset(seed=0, options={"maze_index": maze_index})
    total, done = np.zeros(robots), np.zeros(robots, dtype=bool)
    success, path_m = np.zeros(robots, dtype=bool), np.zeros(robots)
    while not done.all():
        obs, reward, terminated, truncated, info = envs.step(actions(params, obs, hidden))
        total += np.where(done, 0.0, reward)  # episodes after the first one (autoreset) do not count
        ended = (terminated | truncated) & ~done
        success[ended], path_m[ended] = info["success"][ended], info["path_length_m"][ended]
        done |= ended
    return {"return": total, "success": success, "path_m": path_m}


def test_mazes(count: int) -> list:
    """The first `count` kim209 test mazes from ../shared, or generated mazes when it is missing."""
    from evolution_manager.experiment.tasks import default_test_envs_dir
    from footbot_sim.envset import environment_files

    from footbot_sim import generate_environment, load_environment

    directory = default_test_envs_dir()
    if directory.is_dir():
        return [load_environment(path) for path in environment_files([directory])[:count]]
    return [generate_environment(50_000 + i) for i in range(count)]


def main(argv: list[str] | None = None) -> int:
    """Train with CMA-ES on generated mazes, then compare the best policy with I-Bug on test mazes."""
    parser = argparse.ArgumentParser(description="CMA-ES on a fixed-topology policy vs I-Bug")
    parser.add_argument("--generations", type=int, default=40, help="CMA-ES generations")
    parser.add_argument("--train-mazes", type=int, default=8, help="fresh training mazes per generation")
    parser.add_argument("--test-mazes", type=int, default=50, help="test mazes for the comparison")
    parser.add_argument("--hidden", type=int, default=6, help="hidden units of the policy")
    parser.add_argument("--time-limit-s", type=float, default=300.0, help="episode limit in seconds")
    parser.add_argument("--seed", type=int, default=1, help="CMA-ES seed")
    args = parser.parse_args(argv)

    import cma
    import evolution_manager.gym  # noqa: F401  (registers neatnav/FootbotMaze-v0)
    import gymnasium

    from ibug_controller import run_ibug

    es = cma.CMAEvolutionStrategy(
        np.zeros(n_parameters(args.hidden)), 0.5, {"seed": args.seed, "verbose": -9}
    )
    k = args.train_mazes
    envs = gymnasium.make_vec(
        "neatnav/FootbotMaze-v0",
        num_envs=es.popsize * k,
        vectorization_mode="vector_entry_point",
        generator_seed=10_000,
        n_mazes=args.generations * k,
        time_limit_s=args.time_limit_s,
        progress_reward=0.02,  # reward units per metre closer to the goal: a signal before any success
    )
    best_params, best_fitness = None, -np.inf
    for generation in range(args.generations):
        candidates = np.array(es.ask())
        # Robot r = candidate r // k in maze r % k of this generation's k fresh mazes.
        mazes = generation * k + np.tile(np.arange(k), es.popsize)
        outcome = run_once(envs, np.repeat(candidates, k, axis=0), mazes, args.hidden)
        fitness = outcome["return"].reshape(es.popsize, k).mean(axis=1)
        es.tell(list(candidates), list(-fitness))  # cma minimises
        if fitness.max() > best_fitness:
            best_fitness, best_params = float(fitness.max()), candidates[int(fitness.argmax())]
        successes = f"{outcome['success'].sum()}/{outcome['success'].size}"
        print(
            f"CMA-ES generation {generation + 1}/{args.generations}: best {fitness.max():.3f}, "
            f"mean {fitness.mean():.3f}, successes {successes}"
        )

    mazes = test_mazes(args.test_mazes)
    test = gymnasium.make_vec(
        "neatnav/FootbotMaze-v0",
        num_envs=len(mazes),
        vectorization_mode="vector_entry_point",
        maze=mazes,
        time_limit_s=args.time_limit_s,
    )
    outcome = run_once(test, np.tile(best_params, (len(mazes), 1)), np.arange(len(mazes)), args.hidden)
    ratio = (outcome["path_m"] + 1.0) / test.unwrapped.settings.astar_m  # the paper's trajectory / A*
    ibug = run_ibug(
        mazes, None, success_radius_m=1.0, time_limit_ticks=round(args.time_limit_s * TICKS_PER_S)
    )
    print(f"test on {len(mazes)} mazes (1 m goal radius, {args.time_limit_s:g} s):")
    print(
        f"  CMA-ES policy: success {100 * outcome['success'].mean():.1f} %, "
        f"trajectory/A* mean {ratio.mean():.3f}, median {np.median(ratio):.3f}"
    )
    print(
        f"  I-Bug 2:       success {100 * ibug['success_rate']:.1f} %, trajectory/A* mean "
        f"{ibug['traj_astar_mean']:.3f}, median {ibug['traj_astar_median']:.3f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
