"""Monte Carlo robustness sweeps: draw models, the runs, their summary."""
