"""One evolutionary run and campaigns of runs: the loop, config, checkpoints, CSV and MCAP logs, files."""
