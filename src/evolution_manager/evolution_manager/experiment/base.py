"""What one experiment is, as one object: `Experiment`.

An experiment gathers everything that differs between, say, the paper's bearing and no-bearing tasks:
- the controller I/O (`io`: sensors, network inputs and outputs) and the controller that runs a genome
  (`make_policy`, a footbot_sim BatchedPolicy; the paper's network I/O by default);
- the trials of a generation (`trials`) and their fitness (`score`, per trial; the task aggregates);
- the run defaults: trials per generation, episode limit, generations, the NEAT preset per method and the
  start genome (`start_genome`, bias + inputs -> every output by default);
- whether the run is tested on a test set (`test_set`), what `neatnav evaluate` runs when it is given no
  environments (`evaluation_environments`) and adds to each genome's summary (`evaluation_summary`);
- how the report shows it (`fitness_units`, and `test_set`: test-set tables and I-Bug comparisons, else
  the solved-runs table).
The registry (`experiment.registry`) holds experiments by name; nothing else branches on the name. A new
experiment is one module defining an `Experiment` subclass and a module-level `EXPERIMENT` (see
docs/interfaces.md for a worked example).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from footbot_sim.constants import TICKS_PER_S
from neatgru_controller.task_io import TaskIO

from evolution_manager.experiment.trials import Outcomes, TrialRecipe, TrialSet

if TYPE_CHECKING:
    from footbot_sim.environment import Environment
    from footbot_sim.policy import BatchedPolicy
    from neatgru_controller.genome import Genome


@dataclass(frozen=True, eq=False)
class Experiment:
    """One experiment: subclass it and implement `trials` and `score` (the other hooks have defaults)."""

    name: str  # the registry key, `--experiment NAME`, recorded in config.toml
    io: TaskIO  # controller I/O; `io.experiment` must equal `name`
    description: str  # a few words for --help, e.g. "maze navigation"
    trials_per_generation: int  # the default `--trials`
    time_limit_ticks: int  # the default training episode limit (0.1 s ticks)
    generations: int  # the default `--generations`
    presets: Mapping[str, str] = field(default_factory=dict)  # method -> NEAT preset (PRESETS name)
    test_set: bool = False  # tested on the test mazes every `test_every` generations (the report's tables)
    fitness_units: str = "fitness"  # the report's fitness axis label
    trials_description: str = "its trials"  # what the trials are, for titles ("on <this>")
    summary_fitness: str | None = None  # `neatnav evaluate`: summary key of the per-trial fitness, if any

    def __post_init__(self) -> None:
        if self.io.experiment != self.name:
            raise ValueError(f"experiment {self.name!r}: its io names experiment {self.io.experiment!r}")

    # ---- run defaults --------------------------------------------------------------------------------
    @property
    def time_limit_s(self) -> float:
        """The default training episode limit in seconds."""
        return self.time_limit_ticks / TICKS_PER_S

    def preset(self, method: str) -> str:
        """The NEAT preset of `method` (ValueError naming the methods this experiment has presets for)."""
        try:
            return self.presets[method]
        except KeyError:
            known = ", ".join(self.presets) or "none"
            raise ValueError(
                f"experiment {self.name!r}: no NEAT preset for method {method!r} (known: {known})"
            ) from None

    def start_genome(self) -> Genome:
        """The genome every run starts from: bias + inputs, each connected to every output (facts §1)."""
        from neatgru_controller.population import start_genome

        return start_genome(self.io.n_inputs - 1, self.io.n_outputs)

    # ---- trials, controller and fitness ------------------------------------------------------------
    def trials(self, task: TrialRecipe, generation: int, *, with_astar: bool = True) -> TrialSet:
        """The trials every genome of `generation` runs (deterministic given the task and generation).

        `with_astar=False` may skip the A* lengths (NaN), which only scoring needs: a worker's rebuild.
        """
        raise NotImplementedError(f"experiment {self.name!r} does not define its trials")

    def score(self, outcomes: Outcomes, trials: TrialSet) -> np.ndarray:
        """Per-trial fitness [n_genomes, n_trials] (higher is better)."""
        raise NotImplementedError(f"experiment {self.name!r} does not define its fitness")

    def make_policy(self, genomes: Sequence[Genome], net_index: np.ndarray) -> BatchedPolicy:
        """The controller of robot r: genome `net_index[r]`, through the paper's network I/O (facts §3)."""
        from neatgru_controller.policy import GenomePolicy

        return GenomePolicy.from_genomes(list(genomes), net_index, self.name)

    # ---- `neatnav evaluate` -------------------------------------------------------------------------------
    def evaluation_environments(self) -> list[Environment] | None:
        """The environments `neatnav evaluate` runs, or None: the user gives them (`--envs`)."""
        return None

    def evaluation_summary(self, final_distance_m: np.ndarray, collided: np.ndarray) -> dict[str, Any]:
        """What `neatnav evaluate` adds to one genome's summary.json (its episodes' final distances and
        crash flags, one per environment); under `summary_fitness` when that is set."""
        return {}
