"""Integration schemes (for the simulation-speed issue): each candidate
``SimulatorConfig`` against a tight-accuracy reference run, on the 1 ms
sample-and-hold scenarios ``disturbance`` and ``noise`` or, with
``smooth``, on ``nominal`` and ``payload`` (looser error control only:
their steps are bounded by the MPC's 10 ms events and the loop's fastest
mode, not by accuracy).

Prints one Markdown row per (scenario, candidate): wall time, real-time
factor, steps, the largest settling-time difference from the reference
[s] and the largest relative steady-RMSE difference [%].

    .venv/bin/python docs/experiments/integrators.py [smooth] [DURATION_S]
"""

from __future__ import annotations

import copy
import sys

from pydrake.systems.analysis import SimulatorConfig

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario

SCENARIOS = ("disturbance", "noise")
SMOOTH_SCENARIOS = ("nominal", "payload")
def _config(
    scheme: str, max_step_s: float, accuracy: float | None = None
) -> SimulatorConfig:
    """Error-controlled at ``accuracy``, or fixed steps of ``max_step_s``
    if no accuracy is given."""
    config = SimulatorConfig(
        integration_scheme=scheme,
        max_step_size=max_step_s,
        use_error_control=accuracy is not None,
    )
    if accuracy is not None:
        config.accuracy = accuracy
    return config


REFERENCE = _config("runge_kutta3", 0.001, 1e-7)
CANDIDATES = {
    "rk3, accuracy 1e-4, h ≤ 10 ms (default)": _config(
        "runge_kutta3", 0.01, 1e-4
    ),
    "rk3, accuracy 1e-4, h ≤ 1 ms": _config("runge_kutta3", 0.001, 1e-4),
    "rk3, accuracy 1e-3, h ≤ 1 ms": _config("runge_kutta3", 0.001, 1e-3),
    "rk2 fixed 1 ms": _config("runge_kutta2", 0.001),
    "rk3 fixed 1 ms": _config("runge_kutta3", 0.001),
    "rk2 fixed 0.5 ms": _config("runge_kutta2", 0.0005),
    "semi-explicit Euler fixed 1 ms": _config("semi_explicit_euler", 0.001),
    "explicit Euler fixed 1 ms": _config("explicit_euler", 0.001),
}
SMOOTH_CANDIDATES = {
    "rk3, accuracy 1e-4, h ≤ 10 ms (default)": _config(
        "runge_kutta3", 0.01, 1e-4
    ),
    "rk3, accuracy 1e-3, h ≤ 10 ms": _config("runge_kutta3", 0.01, 1e-3),
    "rk3, accuracy 1e-2, h ≤ 10 ms": _config("runge_kutta3", 0.01, 1e-2),
}


def _run(name: str, config: SimulatorConfig, duration: float) -> dict:
    scenario = load_scenario(name)
    scenario.simulator_config = copy.deepcopy(config)
    return simulate(scenario, duration_s=duration).metrics


def _row(name: str, label: str, metrics: dict, reference: dict) -> str:
    settling = max(
        abs(a - b)
        for a, b in zip(
            metrics["settling_time_s"],
            reference["settling_time_s"],
            strict=True,
        )
    )
    rmse = "–"
    if metrics["rmse_steady_rad"] is not None:
        pairs = zip(
            metrics["rmse_steady_rad"],
            reference["rmse_steady_rad"],
            strict=True,
        )
        rmse = f"{100 * max(abs(a - b) / b for a, b in pairs):.2f}"
    return (
        f"| {name} | {label} | {metrics['wall_time_s']:.1f} "
        f"| {metrics['realtime_factor']:.2f} | {metrics['integrator_steps']} "
        f"| {settling:.3f} | {rmse} | {metrics['status']} |"
    )


def main() -> None:
    arguments = sys.argv[1:]
    smooth = bool(arguments) and arguments[0] == "smooth"
    if smooth:
        arguments = arguments[1:]
    duration = float(arguments[0]) if arguments else 10.0
    scenarios = SMOOTH_SCENARIOS if smooth else SCENARIOS
    candidates = SMOOTH_CANDIDATES if smooth else CANDIDATES
    print(
        "| scenario | scheme | wall [s] | real-time | steps "
        "| Δ settling [s] | Δ steady RMSE [%] | status |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name in scenarios:
        reference = _run(name, REFERENCE, duration)
        print(_row(name, "reference: rk3 1e-7, h ≤ 1 ms", reference, reference))
        for label, config in candidates.items():
            print(_row(name, label, _run(name, config, duration), reference))


if __name__ == "__main__":
    main()
