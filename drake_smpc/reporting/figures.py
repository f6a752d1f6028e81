"""The comparison's figures (the paper's Fig. 5–9), drawn from runs made
already (``studies.compare`` makes them)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from drake_smpc.arm.plant import driven_joint_labels
from drake_smpc.closed_loop.simulation import SimulationResult
from drake_smpc.reporting.plots import (
    plot_errors,
    plot_robustness,
    plot_torques,
)


@dataclass
class ComparisonRuns:
    """The runs each figure draws.

    Attributes:
        scenario: the scenario of Fig. 5 and 7.
        results: its runs, by controller (Fig. 5: all of them).
        mpc_variants: the controllers of Fig. 7 (drawn with two or more).
        torques: Fig. 6's runs (the reference change), by controller.
        robustness: Fig. 8's and 9's SM-ATMPC run, by figure number.
    """

    scenario: str
    results: dict[str, SimulationResult]
    mpc_variants: list[str] = field(default_factory=list)
    torques: dict[str, SimulationResult] = field(default_factory=dict)
    robustness: dict[int, SimulationResult] = field(default_factory=dict)


def _logs(results: dict[str, SimulationResult]) -> dict[str, dict]:
    return {name: result.logs for name, result in results.items()}


def _diverged(results: dict[str, SimulationResult]) -> dict[str, float]:
    """Controller → the time its run diverged (runs that did)."""
    return {
        name: result.metrics["diverged_at_s"]
        for name, result in results.items()
        if result.metrics["status"] != "ok"
    }


def write_figures(runs: ComparisonRuns, out: Path) -> list[Path]:
    """Fig. 5–9, those ``runs`` has the runs of, into ``out``."""
    results, scenario = runs.results, runs.scenario
    first = next(iter(results.values()))
    labels = driven_joint_labels(first.closed_loop.plant)
    paths = plot_errors(
        _logs(results),
        f"Fig. 5: tracking errors of every controller ('{scenario}')",
        labels,
        out / "fig5_tracking_errors",
        _diverged(results),
    )
    variants = {n: results[n] for n in runs.mpc_variants if n in results}
    if len(variants) > 1:
        paths += plot_errors(
            _logs(variants),
            f"Fig. 7: SM-MPC against CMPC, CMPC-2, CMPC-3 ('{scenario}')",
            labels,
            out / "fig7_mpc_variants",
            _diverged(variants),
        )
    if runs.torques:
        paths += plot_torques(
            _logs(runs.torques),
            "Fig. 6: controller torques when the reference changes",
            labels,
            out / "fig6_torques_reference_change",
            _diverged(runs.torques),
        )
    for number, result in sorted(runs.robustness.items()):
        paths += plot_robustness(
            result.logs,
            f"Fig. {number}: SM-ATMPC, {result.scenario.description}",
            labels,
            out / f"fig{number}_{result.scenario.name}",
        )
    return paths
