"""evolution_manager, the library of neatnav's evolution, in layers (each imports only those below it):

- `experiment/`: what an experiment is (`Experiment` objects in a registry: the paper's bearing and
  no-bearing, plus plugins), their tasks and fitness;
- `ros/`: the ROS 2 protocol (no rclpy), QoS, node processes, evaluation client, episodes and bags;
- `evaluation/`: evaluators (in-process, processes, ROS workers), work items, test-set showcases;
- `run/`: the run loop, config, checkpoints, CSV / MCAP logs, atomic writes, campaigns;
- `report/`: discovery of runs, figures, tables;
- `nodes/`: ROS 2 node shells over the above.
The `neatnav` application package (CLI, demo, benchmarks) sits above it.

Public names (imported on first use): `make_task(experiment, seed)` (the paper's bearing / no-bearing
training task), `make_evaluator(backend, workers)` (in-process, processes or ROS workers), `evolve(fitness,
generations=..., seed=...)` (a search on your own fitness function, neat-python style; see
evolution_manager.api) with `EvolveResult`, the reporters `StdoutReporter` and `StatisticsReporter`,
`Checkpointer` / `restore_checkpoint` (save and continue an `evolve` search, JSON) and `ParallelEvaluator`
(a per-genome `eval_genome(genome, config)` over processes or Ray);
for new experiments and objectives: `Experiment`, `get_experiment`, `register_experiment`, `Evaluation`
(what `Evaluator.evaluate` returns) and `Objective` (docs/interfaces.md has a worked example of each).
The Gymnasium environments register on `import evolution_manager.gym` (or `import neatnav`).
"""

from footbot_sim.lazy_exports import lazy_exports as _lazy_exports

_EXPORTS = {
    "make_task": "evolution_manager.experiment.tasks",
    "make_evaluator": "evolution_manager.evaluation.evaluator",
    "evolve": "evolution_manager.api",
    "EvolveResult": "evolution_manager.api",
    "StatisticsReporter": "evolution_manager.api",
    "StdoutReporter": "evolution_manager.run.reporters",
    "Checkpointer": "evolution_manager.checkpointer",
    "restore_checkpoint": "evolution_manager.checkpointer",
    "ParallelEvaluator": "evolution_manager.evaluation.parallel",
    "Experiment": "evolution_manager.experiment.base",
    "get_experiment": "evolution_manager.experiment.registry",
    "register_experiment": "evolution_manager.experiment.registry",
    "Evaluation": "evolution_manager.evaluation.evaluator",
    "Objective": "evolution_manager.evaluation.objective",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _lazy_exports(__name__, _EXPORTS)
