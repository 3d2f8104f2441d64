"""What the bearing and no-bearing experiments are: their tasks (trials, simulation, scoring) and fitness."""
