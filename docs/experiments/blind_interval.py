"""What no controller can see: the speed a torque disturbance adds before
a sampled loop's torque can answer it (issue "Run it the way a robot runs
it", the ``user`` scenario in the servo form).

A torque applied at t was computed from a measurement of t − latency, and
a measurement misses what happened since the last tick: a disturbance step
just after a tick acts for at least period + latency before any torque
answers it. In that time it adds

    Δq̇_j = (period + latency) · Σ_k |M(q)⁻¹_jk| d_k

to joint j's speed at its worst (each d_k, the disturbance's amplitude on
joint k, of the sign that adds), whatever the controller: a lower bound on
what the loop cannot prevent (a differentiated, filtered velocity sees the
step later still, and the loop's answer is not immediate). Where the
reference runs closer than Δq̇_j to joint j's speed limit, that limit
cannot be kept against the disturbance while the reference is followed.

    .venv/bin/python docs/experiments/blind_interval.py [--simulate]

prints Δq̇ for the ``user`` scenario of integrator_agreement.py at the
servo settings below, with M(q) at the reference's positions where its
speed is within 10 % of its peak, and the room the reference leaves
there; ``--simulate`` adds the largest speed-limit violation of the run in
both forms with the disturbance held 1, 2 and 4 ms (about a minute).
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


def blind_interval_reach(
    scenario, samples: int
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(Σ_k |M⁻¹_jk| d_k [rad/s²], the speed limit less the reference's
    peak speed [rad/s], the joints' labels), per driven joint; M at the
    reference's positions where joint j's speed is within 10 % of its
    peak."""
    closed_loop = build_closed_loop(scenario, controller_params_for(scenario))
    plant = closed_loop.plant
    context = plant.CreateDefaultContext()
    times = np.linspace(0.0, scenario.duration_s, samples)
    positions = sample_reference(closed_loop.reference, times)
    speeds = np.abs(sample_reference(closed_loop.reference, times, 1))
    peaks = speeds.max(axis=1)
    n = plant.num_velocities()
    amplitude = np.broadcast_to(scenario.disturbance.amplitude_nm, n)
    reach = np.zeros(n)
    for i, q in enumerate(positions.T):
        near_peak = speeds[:, i] >= 0.9 * peaks
        if not near_peak.any():
            continue
        plant.SetPositions(context, q)
        inverse = np.linalg.inv(plant.CalcMassMatrix(context))
        reach = np.where(
            near_peak, np.maximum(reach, np.abs(inverse) @ amplitude), reach
        )
    room = scenario.constraints.velocity_limits() - peaks
    return reach, room, driven_joint_labels(plant)


def measured_violations() -> list[str]:
    """One line per hold time and form: the run's status and its largest
    speed-limit violation (checked at every integrator step)."""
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
    """Prints the bound (and with ``--simulate`` the measured runs)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--simulate", action="store_true")
    arguments = parser.parse_args(argv)
    smoke = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
    scenario = user_scenario()
    reach, room, labels = blind_interval_reach(scenario, 61 if smoke else 601)
    print(
        f"user scenario ({', '.join(labels)}), ±"
        f"{scenario.disturbance.amplitude_nm:g} N·m, payload "
        f"{scenario.plant.payload_kg:g} kg: Σ_k |M⁻¹_jk| d_k near the peak "
        f"speeds {np.round(reach, 1)} rad/s²"
    )
    print(f"room the reference leaves below the speed limits: "
          f"{np.round(room, 3)} rad/s")  # fmt: skip
    for period, latency in SETTINGS:
        gained = reach * (period + latency)
        short = [labels[j] for j in np.flatnonzero(gained > room)]
        print(
            f"period {period * 1e3:g} ms + latency {latency * 1e3:g} ms: "
            f"speed a disturbance step adds before any torque answers "
            f"{np.round(gained, 3)} rad/s; more than the room on "
            f"{', '.join(short) or 'no joint'}"
        )
    if arguments.simulate:
        print("measured (the scenario's random disturbance):")
        print("\n".join(measured_violations()))


if __name__ == "__main__":
    main()
