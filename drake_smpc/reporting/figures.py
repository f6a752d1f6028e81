"""The comparison's figures (the paper's Fig. 5–8)."""

from __future__ import annotations

from pathlib import Path

from drake_smpc.closed_loop.registry import ANNC, SM_ATMPC, mpc_variants
from drake_smpc.closed_loop.simulation import (
    SimulationResult,
    joint_labels,
)
from drake_smpc.config.loading import load_scenario
from drake_smpc.reporting.plots import (
    plot_errors,
    plot_robustness,
    plot_torques,
)
from drake_smpc.studies.compare import (
    DISTURBANCE_SCENARIO,
    NOISE_SCENARIO,
    REFERENCE_CHANGE_SCENARIO,
    Comparison,
)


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
    variants = [
        name for name in mpc_variants(comparison.params) if name in controllers
    ]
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
