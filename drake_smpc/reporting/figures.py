"""The comparison's figures (the paper's Fig. 5–8)."""

from __future__ import annotations

from pathlib import Path

from drake_smpc.closed_loop.registry import ANNC, SM_ATMPC, mpc_variants
from drake_smpc.closed_loop.simulation import (
    SimulationResult,
    joint_labels,
)
from drake_smpc.config.scenario import QuinticWaypoints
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


def _diverged(results: dict[str, SimulationResult]) -> dict[str, float]:
    """Controller → the time its run diverged (runs that did)."""
    return {
        name: result.metrics["diverged_at_s"]
        for name, result in results.items()
        if result.metrics["status"] != "ok"
    }


def write_figures(
    comparison: Comparison,
    scenario: str,
    controllers: list[str],
    out: Path,
    own_scenario_only: bool = False,
) -> list[Path]:
    """Fig. 5–9 (those the controller selection allows).

    Fig. 6, 8 and 9 come from the shipped reference-change, disturbance
    and noise scenarios; with ``own_scenario_only`` (a user's scenario
    file, perhaps of another arm) nothing else is run, and each of them is
    drawn from ``scenario`` itself only if it has what the figure shows
    (waypoints, a disturbance, observation noise)."""
    results = comparison.results[scenario]
    labels = joint_labels(next(iter(results.values())).closed_loop)
    paths = plot_errors(
        _logs(results, controllers),
        f"Fig. 5: tracking errors of every controller ('{scenario}')",
        labels,
        out / "fig5_tracking_errors",
        _diverged(results),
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
            _diverged(results),
        )
    if SM_ATMPC not in controllers:
        return paths
    sources = _figure_sources(comparison, scenario, own_scenario_only)
    changing = [name for name in (ANNC, SM_ATMPC) if name in controllers]
    if sources[6] is not None:
        torques = {name: comparison.run(sources[6], name) for name in changing}
        paths += plot_torques(
            _logs(torques, changing),
            "Fig. 6: controller torques when the reference changes",
            labels,
            out / "fig6_torques_reference_change",
            _diverged(torques),
        )
    for number in (8, 9):
        if sources[number] is None:
            continue
        result = comparison.run(sources[number], SM_ATMPC)
        paths += plot_robustness(
            result.logs,
            f"Fig. {number}: SM-ATMPC, {result.scenario.description}",
            labels,
            out / f"fig{number}_{result.scenario.name}",
        )
    return paths


def _figure_sources(
    comparison: Comparison, scenario: str, own_scenario_only: bool
) -> dict[int, str | None]:
    """The scenario each of Fig. 6, 8, 9 is drawn from (None: not drawn)."""
    if not own_scenario_only:
        return {
            6: REFERENCE_CHANGE_SCENARIO,
            8: DISTURBANCE_SCENARIO,
            9: NOISE_SCENARIO,
        }
    config = next(iter(comparison.results[scenario].values())).scenario
    return {
        6: scenario if isinstance(config.reference, QuinticWaypoints) else None,
        8: scenario if config.disturbance.amplitude_nm > 0.0 else None,
        9: scenario if config.observation_noise.relative > 0.0 else None,
    }
