"""The paper's comparison study: every controller on the same scenarios.

``run_comparison`` simulates each (scenario, controller) pair once and
writes ``comparison.json`` ({scenario: {controller: metrics}}),
``comparison.md`` (the Table-1 analogue) and the figures of the paper's
Fig. 5–9.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drake_smpc.config import (
    ControllerParams,
    load_scenario,
    load_scenario_source,
)
from drake_smpc.controllers import ANNC, SM_ATMPC
from drake_smpc.plotting import (
    plot_errors,
    plot_robustness,
    plot_torques,
)
from drake_smpc.progress import ProgressBar
from drake_smpc.simulation import SimulationResult, joint_labels, simulate

MPC_VARIANTS = (SM_ATMPC, "cmpc", "cmpc-2", "cmpc-3")
REFERENCE_CHANGE_SCENARIO = "reference-change"
DISTURBANCE_SCENARIO = "disturbance"
NOISE_SCENARIO = "noise"


@dataclass
class Comparison:
    """Metrics (and logs, for the figures) of every run made."""

    params: ControllerParams
    duration_s: float | None
    progress: Callable[[str, str, float], ProgressBar] | None = None
    results: dict[str, dict[str, SimulationResult]] = field(
        default_factory=dict
    )

    def run(self, scenario: str, controller: str) -> SimulationResult:
        """Simulates (scenario, controller) once; later calls reuse it.
        ``scenario``: a shipped scenario's name or a scenario file's path;
        results are kept under the scenario's name."""
        config = load_scenario_source(scenario)
        scenario = config.name
        by_controller = self.results.setdefault(scenario, {})
        if controller not in by_controller:
            duration = self.duration_s or config.duration_s
            bar = (
                self.progress(scenario, controller, duration)
                if self.progress
                else None
            )
            by_controller[controller] = simulate(
                config,
                self.params,
                duration_s=self.duration_s,
                controller=controller,
                progress=bar.callback if bar else None,
            )
            if bar:
                bar.close()
        return by_controller[controller]

    def metrics(self, scenarios: list[str]) -> dict[str, dict[str, Any]]:
        return {
            scenario: {
                name: result.metrics
                for name, result in self.results[scenario].items()
            }
            for scenario in scenarios
        }


def _joints(values: list[float] | None, digits: str) -> str:
    if values is None:
        return "–"
    return " / ".join(format(value, digits) for value in values)


def _value(value: Any, digits: str, scale: float = 1.0) -> str:
    return "–" if value is None else format(value * scale, digits)


def table_rows(metrics: dict[str, dict[str, Any]]) -> list[str]:
    """The Table-1 analogue for one scenario, as Markdown rows."""
    header = (
        "| controller | settling time [s] | RMSE [rad] | RMSE t≥2 s [rad] "
        "| max \\|e\\| t≥2 s [rad] | IAE [rad·s] | max \\|τ\\| [N·m] "
        "| torque variation [N·m] | q / q̇ violation | MPC solve median [µs] "
        "| NN nodes F / B | real-time |"
    )
    rows = [header, "|" + "---|" * 12]
    for name, m in metrics.items():
        solve = m["mpc_solve_time_s"]
        nodes = m["nn_nodes"]
        node_text = (
            "–"
            if nodes is None
            else f"{nodes['f']} / {'–' if nodes['b'] is None else nodes['b']}"
        )
        rows.append(
            f"| {name} | {_joints(m['settling_time_s'], '.2f')} "
            f"| {_joints(m['rmse_rad'], '.1e')} "
            f"| {_joints(m['rmse_steady_rad'], '.1e')} "
            f"| {_joints(m['max_abs_error_steady_rad'], '.1e')} "
            f"| {_joints(m['iae_rad_s'], '.3f')} "
            f"| {_joints(m['max_abs_torque_nm'], '.1f')} "
            f"| {_joints(m['torque_total_variation_nm'], '.0f')} "
            f"| {m['max_position_violation_rad']:.3g} / "
            f"{m['max_velocity_violation_rad_s']:.3g} "
            f"| {_value(solve and solve['median'], '.0f', 1e6)} "
            f"| {node_text} | {m['realtime_factor']:.1f}× |"
        )
    return rows


def joint_header(metrics: dict[str, dict[str, Any]]) -> str:
    """Which joint each per-joint value belongs to ("joint 2 / joint 4 /
    joint 6")."""
    first = next(iter(metrics.values()))
    names = first.get("joints") or []
    return "Per-joint values: " + " / ".join(names) + "."


def terminal_rows(metrics: dict[str, dict[str, Any]]) -> list[str]:
    """The same table for a terminal: the joint header, no Markdown
    escapes."""
    rows = [row.replace("\\|", "|") for row in table_rows(metrics)]
    return [joint_header(metrics), *rows]


def markdown_report(
    metrics: dict[str, dict[str, dict[str, Any]]], command: str
) -> str:
    """comparison.md: one table per scenario, with the command that made it."""
    lines = [
        "# Controller comparison (the paper's Table 1)",
        "",
        f"Produced by `{command}`. Settling = last time |q − q_d| > 0.01 "
        "rad; “–” = not applicable.",
    ]
    for scenario, by_controller in metrics.items():
        lines += ["", f"## Scenario `{scenario}`", ""]
        lines += [joint_header(by_controller), ""]
        lines += table_rows(by_controller)
    return "\n".join(lines) + "\n"


def _logs(results: dict[str, SimulationResult], names) -> dict[str, dict]:
    return {name: results[name].logs for name in names if name in results}


def write_figures(
    comparison: Comparison, scenario: str, controllers: list[str], out: Path
) -> list[Path]:
    """Fig. 5–9 (those the controller selection allows)."""
    results = comparison.results[scenario]
    labels = joint_labels(next(iter(results.values())).closed_loop)
    paths = plot_errors(
        _logs(results, controllers),
        f"Fig. 5: tracking errors of every controller ('{scenario}')",
        labels,
        out / "fig5_tracking_errors",
    )
    variants = [name for name in MPC_VARIANTS if name in controllers]
    if len(variants) > 1:
        paths += plot_errors(
            _logs(results, variants),
            f"Fig. 7: SM-MPC against CMPC, CMPC-2, CMPC-3 ('{scenario}')",
            labels,
            out / "fig7_mpc_variants",
        )
    if SM_ATMPC not in controllers:
        return paths
    changing = [name for name in (ANNC, SM_ATMPC) if name in controllers]
    for name in changing:
        comparison.run(REFERENCE_CHANGE_SCENARIO, name)
    paths += plot_torques(
        _logs(comparison.results[REFERENCE_CHANGE_SCENARIO], changing),
        "Fig. 6: controller torques when the reference changes",
        labels,
        out / "fig6_torques_reference_change",
    )
    for number, robustness in ((8, DISTURBANCE_SCENARIO), (9, NOISE_SCENARIO)):
        result = comparison.run(robustness, SM_ATMPC)
        description = load_scenario(robustness).description
        paths += plot_robustness(
            result.logs,
            f"Fig. {number}: SM-ATMPC, {description}",
            labels,
            out / f"fig{number}_{robustness}",
        )
    return paths
