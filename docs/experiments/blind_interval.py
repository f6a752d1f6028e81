"""What no controller can see: the speed a torque disturbance adds before
a sampled loop's torque can answer it (issue "Run it the way a robot runs
it", the ``user`` scenario in the servo form).

A torque applied at t was computed from a measurement of t − latency, and
a measurement misses what happened since the last tick: a disturbance that
starts just after a tick acts for at least period + latency before any
torque answers it. Over that blind interval joint j gains up to

    Δq̇_j = (period + latency) · max_q Σ_k |M(q)⁻¹_jk| · d_k,

whatever the controller (M the arm's mass matrix over the workspace the
reference visits, d_k the disturbance's amplitude on joint k). A
reference that runs closer than Δq̇_j to joint j's speed limit cannot be
followed with the limit kept against that disturbance.

    .venv/bin/python docs/experiments/blind_interval.py [--simulate]

prints that bound for the ``user`` scenario of integrator_agreement.py
(±3 N·m on each joint, 1.2 kg payload) at the servo settings below, and the
room its reference leaves (1.5 − 1.31 rad/s at its peaks); ``--simulate``
adds the largest speed-limit violation of the run in both forms with the
disturbance held 1, 2 and 4 ms (about a minute).
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from integrator_agreement import ROBOT, user_scenario  # noqa: E402

from drake_smpc.arm.plant import driven_joint_labels  # noqa: E402
from drake_smpc.closed_loop.diagram import build_closed_loop  # noqa: E402
from drake_smpc.closed_loop.simulation import simulate  # noqa: E402
from drake_smpc.config.loading import controller_params_for  # noqa: E402
from drake_smpc.systems.reference import sample_reference  # noqa: E402

# (period, latency) [s] of the servo settings the issue names
SETTINGS = ((0.001, 0.001), (0.001, 0.003), (0.002, 0.002))


def disturbance_accelerations(
    scenario, samples: int
) -> tuple[np.ndarray, list[str]]:
    """(max over the reference's positions of Σ_k |M⁻¹_jk| d_k [rad/s²]
    per driven joint, the joints' labels)."""
    closed_loop = build_closed_loop(scenario, controller_params_for(scenario))
    plant = closed_loop.plant
    context = plant.CreateDefaultContext()
    times = np.linspace(0.0, scenario.duration_s, samples)
    positions = sample_reference(closed_loop.reference, times)
    amplitude = scenario.disturbance.amplitude_nm
    worst = np.zeros(plant.num_velocities())
    for q in positions.T:
        plant.SetPositions(context, q)
        inverse = np.linalg.inv(plant.CalcMassMatrix(context))
        worst = np.maximum(worst, np.abs(inverse).sum(axis=1) * amplitude)
    return worst, driven_joint_labels(plant)


def reference_room(scenario, samples: int) -> np.ndarray:
    """The speed limit less the reference's peak speed, per joint."""
    closed_loop = build_closed_loop(scenario, controller_params_for(scenario))
    times = np.linspace(0.0, scenario.duration_s, samples)
    speeds = sample_reference(closed_loop.reference, times, 1)
    limits = scenario.constraints.velocity_limits()
    return limits - np.abs(speeds).max(axis=1)


def measured_violations() -> list[str]:
    lines = []
    for hold, servo in itertools.product((0.001, 0.002, 0.004), (None, ROBOT)):
        scenario = user_scenario(hold_s=hold)
        scenario.servo = servo
        metrics = simulate(scenario).metrics
        form = "sampled" if servo else "continuous"
        lines.append(
            f"  held {hold * 1e3:.0f} ms, {form:10s}: status "
            f"{metrics['status']}, speed limit broken by "
            f"{metrics['max_velocity_violation_rad_s']:.3f} rad/s"
        )
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--simulate", action="store_true")
    arguments = parser.parse_args(argv)
    smoke = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
    samples = 61 if smoke else 601
    scenario = user_scenario()
    acceleration, labels = disturbance_accelerations(scenario, samples)
    room = reference_room(scenario, samples)
    print(
        f"user scenario ({', '.join(labels)}): ±3 N·m on each joint, "
        "1.2 kg payload; max_q Σ_k |M⁻¹_jk| d_k = "
        f"{np.round(acceleration, 1)} rad/s²"
    )
    print(f"room the reference leaves below the speed limits: "
          f"{np.round(room, 3)} rad/s")  # fmt: skip
    for period, latency in SETTINGS:
        blind = period + latency
        gained = acceleration * blind
        short = [labels[j] for j in np.flatnonzero(gained > room)]
        print(
            f"period {period * 1e3:g} ms + latency {latency * 1e3:g} ms: "
            f"speed gained before any torque answers "
            f"{np.round(gained, 3)} rad/s; more than the room on "
            f"{', '.join(short) or 'no joint'}"
        )
    if arguments.simulate:
        print("measured (the scenario's random disturbance):")
        print("\n".join(measured_violations()))


if __name__ == "__main__":
    main()
