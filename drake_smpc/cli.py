"""Command line: ``drake-smpc simulate ...`` (also ``python -m drake_smpc``).

Errors in the configuration print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from drake_smpc.config import (
    load_controller_params,
    load_scenario,
    load_scenario_file,
    scenario_names,
)

EXIT_BAD_INPUT = 2


def _write_atomically(path: Path, write) -> None:
    """Writes through a temporary file in the same folder, then renames."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    os.close(handle)
    try:
        write(Path(temporary))
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def write_json(path: Path, data: dict[str, Any]) -> None:
    _write_atomically(
        path, lambda p: p.write_text(json.dumps(data, indent=2) + "\n")
    )


def write_log(path: Path, logs: dict[str, np.ndarray]) -> None:
    def save(temporary: Path) -> None:
        with open(temporary, "wb") as stream:
            np.savez_compressed(stream, **logs)

    _write_atomically(path, save)


def _summary_lines(metrics: dict[str, Any]) -> list[str]:
    def joints(values: list[float], digits: str) -> str:
        return "  ".join(format(v, digits) for v in values)

    rows = [
        (
            "controller / scenario",
            f"{metrics['controller']} / {metrics['scenario']}",
        ),
        ("settling time [s]", joints(metrics["settling_time_s"], "8.2f")),
        ("RMSE t≥2 s [rad]", joints(metrics["rmse_steady_rad"], "8.1e")),
        (
            "max |e| t≥2 s [rad]",
            joints(metrics["max_abs_error_steady_rad"], "8.1e"),
        ),
        ("max |τ| [N·m]", joints(metrics["max_abs_torque_nm"], "8.1f")),
        (
            "limit violation q / q̇",
            f"{metrics['max_position_violation_rad']:.3g} rad / "
            f"{metrics['max_velocity_violation_rad_s']:.3g} rad/s",
        ),
        ("tube violation", f"{metrics['tube_violation_fraction']:.1%}"),
        ("MPC failures", str(metrics["mpc_failures"])),
        (
            "NN nodes F / B",
            f"{metrics['nn_nodes']['f']} / {metrics['nn_nodes']['b']}",
        ),
        ("real-time factor", f"{metrics['realtime_factor']:.1f}x"),
    ]
    if metrics.get("mpc_solve_time_s"):
        times = metrics["mpc_solve_time_s"]
        rows.insert(
            -1,
            (
                "MPC solve median / p99",
                f"{times['median'] * 1e6:.0f} / {times['p99'] * 1e6:.0f} µs",
            ),
        )
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {value}" for label, value in rows]


def run_simulate(arguments: argparse.Namespace) -> int:
    from drake_smpc.plotting import plot_run
    from drake_smpc.simulation import simulate

    if arguments.config:
        scenario = load_scenario_file(arguments.config)
    else:
        scenario = load_scenario(arguments.scenario)
    if arguments.seed is not None:
        scenario.seed = arguments.seed
    params = load_controller_params(arguments.params)
    result = simulate(scenario, params, duration_s=arguments.duration)
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "metrics.json", result.metrics)
    write_log(out / "log.npz", result.logs)
    labels = [f"joint {name}" for name in _actuated_joint_names(result)]
    plot_run(
        result.logs,
        np.asarray(scenario.constraints.position_rad),
        np.asarray(scenario.constraints.velocity_rad_s),
        f"SM-ATMPC, scenario '{scenario.name}'",
        labels,
        out / "tracking",
    )
    print("\n".join(_summary_lines(result.metrics)))
    print(f"wrote {out}/metrics.json, log.npz, tracking.png, tracking.svg")
    return 0


def _actuated_joint_names(result) -> list[str]:
    plant = result.closed_loop.plant
    return [
        plant.get_joint_actuator(index).joint().name().removeprefix("joint")
        for index in plant.GetJointActuatorIndices()
    ]


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-smpc",
        description="Sliding mode-based adaptive tube MPC on a Drake arm.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    simulate = commands.add_parser(
        "simulate", help="run one scenario and write metrics, log and figure"
    )
    source = simulate.add_mutually_exclusive_group()
    source.add_argument(
        "--scenario",
        default="nominal",
        help=f"named scenario: {', '.join(scenario_names())}",
    )
    source.add_argument("--config", help="scenario YAML file")
    simulate.add_argument(
        "--params", help="controller parameter YAML (default: the paper's)"
    )
    simulate.add_argument("--duration", type=float, help="seconds to simulate")
    simulate.add_argument("--seed", type=int, help="random seed")
    simulate.add_argument("--out", required=True, help="output folder")
    simulate.set_defaults(run=run_simulate)
    return parser


def main(argv: list[str] | None = None) -> int:
    arguments = make_parser().parse_args(argv)
    try:
        return arguments.run(arguments)
    except ValueError as error:
        print(f"drake-smpc: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
