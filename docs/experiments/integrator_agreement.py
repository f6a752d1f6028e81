"""Does the integrator decide the result? (issue "Run it the way a robot
runs it", item 2; docs/method.md §15)

For each scenario below, in the continuous form and (``--servo``) the
sampled form at 1 kHz with 1 ms latency, the run with the derived
``SimulatorConfig`` (no ``simulator_config`` in the file) is compared with
an error-controlled reference run (RK3, accuracy 1e-6, steps ≤ 1 ms):
settling within 0.01 s, limit violations within 1e-3, steady RMSE within
10 %, and neither diverged.

    .venv/bin/python docs/experiments/integrator_agreement.py \\
        [--servo] [--plant-step S] [--scenarios nominal,payload,...] \\
        [--duration 6]

``--plant-step S``: the run compared is the arm as a discrete
MultibodyPlant stepping every S seconds (``plant.time_step_s``), the other
way to measure the plant between a sampled loop's ticks (the reference run
stays continuous).

Scenarios: the named ones and ``user`` (quintic waypoints at 87 % of the
speed limit, 1.2 kg payload, ±3 N·m held every 2 ms), with the
disturbance held 1, 2 and 4 ms (``user-1ms``, ``user-4ms``) and without
payload (``user-0kg``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario_source
from drake_smpc.config.scenario import (
    Disturbance,
    JointConstraints,
    QuinticWaypoints,
    Scenario,
    ServoConfig,
)

ROBOT = ServoConfig()  # 1 kHz, 1 ms latency, 6e-6 rad, differentiated
REFERENCE = SimulatorConfig(
    integration_scheme="runge_kutta3",
    accuracy=1e-6,
    max_step_size=0.001,
    use_error_control=True,
)
NAMED = (
    "nominal",
    "payload",
    "no-gravity-compensation",
    "reference-change",
    "disturbance",
    "noise",
    "fast-reference",
    "seven-joint",
)


def user_scenario(hold_s: float = 0.002, payload_kg: float = 1.2) -> Scenario:
    """Quintic waypoints whose segments peak at 1.31 rad/s (87 % of 1.5)."""
    step = [0.7, -0.7, 0.7]
    rest = [0.0, 0.0, 0.0]
    scenario = Scenario(
        name="user",
        duration_s=6.0,
        reference=QuinticWaypoints(
            waypoints=[rest, step, rest, [-v for v in step], rest],
            segment_duration_s=1.0,
        ),
        initial_offset=[0.0, 0.0, 0.0],
        # The paper's limits (the named scenarios'); left out, they would
        # be the model's (±2.09 rad, 3 rad/s).
        constraints=JointConstraints([1.5, 2.0, 2.0], [1.5, 1.5, 1.5]),
        disturbance=Disturbance(amplitude_nm=3.0, period_s=hold_s),
    )
    scenario.plant.payload_kg = payload_kg
    return scenario


def scenario_named(name: str) -> Scenario:
    variants = {
        "user": user_scenario(),
        "user-1ms": user_scenario(hold_s=0.001),
        "user-4ms": user_scenario(hold_s=0.004),
        "user-0kg": user_scenario(payload_kg=0.0),
    }
    return variants.get(name) or load_scenario_source(name)


def agreement(derived: dict, reference: dict) -> list[str]:
    """What disagrees (empty: the integrator did not decide the result)."""
    problems = []
    for metrics, label in ((derived, "derived"), (reference, "reference")):
        if metrics["status"] != "ok":
            problems.append(f"{label} diverged at {metrics['diverged_at_s']}")
    if problems:
        return problems
    settling = np.abs(
        np.subtract(derived["settling_time_s"], reference["settling_time_s"])
    ).max()
    if settling > 0.01:
        problems.append(f"settling differs by {settling:.3f} s")
    for name in ("max_position_violation_rad", "max_velocity_violation_rad_s"):
        if abs(derived[name] - reference[name]) > 1e-3:
            problems.append(f"{name} {derived[name]:.4f} / {reference[name]}")
    if derived["rmse_steady_rad"] is not None:
        ratio = np.asarray(derived["rmse_steady_rad"]) / np.asarray(
            reference["rmse_steady_rad"]
        )
        if np.abs(ratio - 1.0).max() > 0.1:
            problems.append(f"steady RMSE ratio {np.round(ratio, 3)}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--servo", action="store_true")
    parser.add_argument(
        "--scenarios", default=",".join(NAMED + ("user", "user-1ms")
                                        + ("user-4ms", "user-0kg"))
    )  # fmt: skip
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--plant-step", type=float, default=0.0)
    args = parser.parse_args(argv)
    failures = 0
    for name in args.scenarios.split(","):
        scenario = scenario_named(name)
        if args.servo:
            scenario.servo = ROBOT
            if name == "noise":
                scenario.servo = dataclasses.replace(ROBOT, velocity="measured")
        candidate = dataclasses.replace(
            scenario,
            plant=dataclasses.replace(
                scenario.plant, time_step_s=args.plant_step
            ),
        )
        derived = simulate(candidate, duration_s=args.duration).metrics
        reference_scenario = dataclasses.replace(
            scenario, simulator_config=REFERENCE
        )
        reference = simulate(
            reference_scenario, duration_s=args.duration
        ).metrics
        problems = agreement(derived, reference)
        failures += bool(problems)
        print(
            f"{name:>24}: {derived['simulator_config_choice']}; "
            f"{derived['integrator_steps']} / {reference['integrator_steps']} "
            f"steps; settling {derived['settling_time_s']}; "
            + ("agrees" if not problems else "; ".join(problems)),
            flush=True,
        )
    print(f"{failures} of {len(args.scenarios.split(','))} disagree")
    return 1 if failures else 0


if __name__ == "__main__":
    if main():
        sys.exit(1)
