"""Read a run directory (`neatnav evolve --out RUN`): its settings, the fitness curve, the best genome.

.venv/bin/python examples/read_run_dir.py RUN
.venv/bin/python examples/read_run_dir.py            (makes a tiny 3-generation run first)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path


def tiny_run(out: Path) -> Path:
    """A 3-generation, 12-genome bearing run without test evaluations (a few seconds)."""
    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.loop import start_run

    config = RunConfig(
        experiment="bearing",
        method="neat-gru",
        seed=1,
        generations=3,
        population=12,
        trials=2,
        time_limit_s=20.0,
        test_envs="none",
    )
    return start_run(config, out)


def main(argv: list[str] | None = None) -> int:
    """Print a run directory's settings, fitness per generation and best genome."""
    parser = argparse.ArgumentParser(description="read a neatnav run directory")
    parser.add_argument("run", nargs="?", type=Path, help="run directory (default: a tiny new run)")
    args = parser.parse_args(argv)

    from evolution_manager.run.config import RunConfig
    from evolution_manager.run.csvlog import read_rows

    from neatgru_controller import load_genome

    with tempfile.TemporaryDirectory() as tmp:
        run = args.run or tiny_run(Path(tmp) / "run")
        config = RunConfig.load(run / "config.toml")  # [run], [neat] and [sources] tables
        print(
            f"{run}: {config.experiment} / {config.method}, seed {config.seed}, "
            f"{config.population} genomes x {config.generations} generations"
        )
        for key in ("run.population", "run.generations", "run.trials"):
            print(f"  {key} from {config.sources.get(key, '?')}")
        for row in read_rows(run / "generations.csv"):  # one row per generation; values are strings
            print(
                f"  generation {row['generation']}: best {float(row['best']):.4f}, "
                f"mean {float(row['mean']):.4f}, species {row['species']}"
            )
        best = load_genome(run / "genomes" / "best.json")
        print(
            f"  best genome: {len(best.nodes)} nodes, {len(best.gru_nodes)} GRU, "
            f"{sum(c.enabled for c in best.connections)} enabled genes"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
