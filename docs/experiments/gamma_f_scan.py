"""Issue #6 experiment: adaptation gains on the heaviest arm of the sweep.

The nominal scenario on an arm whose links are all 30 % heavier than the
model (the edge of the ±30 % mass model), 5 s runs, SM-ATMPC with the
paper's table except for the adaptation gains varied here. Prints one row
per setting: settling time per joint, velocity-limit violation, steps.

    .venv/bin/python docs/experiments/gamma_f_scan.py
"""

from __future__ import annotations

import copy
import os

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import (
    PARAMS_DIRECTORY,
    load_controller_params,
    load_scenario,
)

MASS_SCALE = 1.3
# DRAKE_SMPC_EXPERIMENT_SMOKE=1: a few seconds, for tests/test_experiments.py.
SMOKE = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
DURATION_S = 0.2 if SMOKE else 5.0
# (Γ_f, σ_f, Γ_B); the first row is the default (docs/method.md's proposal).
SETTINGS = [
    (500.0, 1e-3, 2.0),
    (250.0, 1e-3, 2.0),
    (750.0, 1e-3, 2.0),
    (1000.0, 1e-3, 2.0),
    (1500.0, 1e-3, 2.0),
    (2000.0, 1e-3, 2.0),
    (1000.0, 1e-4, 2.0),
    (1000.0, 1e-3, 20.0),
    (1000.0, 1e-3, 100.0),
]


def main() -> None:
    scenario = load_scenario("nominal")
    scenario.plant.mass_scale = MASS_SCALE
    print(f"mass scale {MASS_SCALE}, {DURATION_S:g} s runs")
    print("Γ_f     σ_f     Γ_B   settling [s] per joint  q̇ over [rad/s]  steps")
    for learning_f, sigma_f, learning_b in SETTINGS[:1] if SMOKE else SETTINGS:
        # The scan is of reconstruction v1's tube-error law (50).
        params = copy.deepcopy(
            load_controller_params(PARAMS_DIRECTORY / "reconstruction-v1.yaml")
        )
        params.auxiliary.f_network.learning_rate = learning_f
        params.auxiliary.f_network.sigma_modification = sigma_f
        params.auxiliary.b_network.learning_rate = learning_b
        metrics = simulate(scenario, params, duration_s=DURATION_S).metrics
        settling = " / ".join(f"{t:.2f}" for t in metrics["settling_time_s"])
        print(
            f"{learning_f:<7g} {sigma_f:<7g} {learning_b:<5g} {settling:<23} "
            f"{metrics['max_velocity_violation_rad_s']:<15.3f} "
            f"{metrics['integrator_steps']}"
        )


if __name__ == "__main__":
    main()
