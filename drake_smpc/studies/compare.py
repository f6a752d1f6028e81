"""``compare``: every controller on the named scenarios, with the same
parameters and seeds, and the runs the paper's figures draw; the files
are written by ``reporting`` as the runs end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from drake_smpc.closed_loop.registry import ANNC, SM_ATMPC, mpc_variants
from drake_smpc.closed_loop.simulation import (
    SimulationResult,
    simulate,
)
from drake_smpc.config.loading import load_scenario_source, paper_scenario_names
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.scenario import QuinticWaypoints
from drake_smpc.reporting.figures import ComparisonRuns, write_figures
from drake_smpc.reporting.progress import ProgressBar
from drake_smpc.reporting.run_files import write_run
from drake_smpc.reporting.study_files import write_comparison_report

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
    # The scenarios run only for Fig. 6, 8 and 9 (``run_comparison``).
    figure_only: list[str] = field(default_factory=list)

    def run(self, scenario: str, controller: str) -> SimulationResult:
        """Simulates (scenario, controller) once; later calls reuse it.
        ``scenario``: a shipped scenario's name or a scenario file's path,
        or the name of a scenario run already (a file's too); results are
        kept under the scenario's name."""
        made = self.results.get(scenario, {})
        if controller in made:
            return made[controller]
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


def figure_runs(
    comparison: Comparison,
    scenario: str,
    controllers: list[str],
    own_scenario_only: bool = False,
) -> ComparisonRuns:
    """The runs Fig. 5–9 draw, making those not made yet.

    Fig. 6, 8 and 9 come from the shipped reference-change, disturbance
    and noise scenarios (SM-ATMPC and, for Fig. 6, ANNC); with
    ``own_scenario_only`` (a user's scenario file, perhaps of another arm)
    nothing else is run, and each of them is drawn from ``scenario`` itself
    only if it has what the figure shows (waypoints, a disturbance,
    observation noise)."""
    results = comparison.results[scenario]
    runs = ComparisonRuns(
        scenario,
        {name: results[name] for name in controllers if name in results},
        [n for n in mpc_variants() if n in controllers],
    )
    if SM_ATMPC not in controllers:
        return runs
    sources = _figure_sources(comparison, scenario, own_scenario_only)
    if sources[6] is not None:
        runs.torques = {
            name: comparison.run(sources[6], name)
            for name in (ANNC, SM_ATMPC)
            if name in controllers
        }
    for number in (8, 9):
        if sources[number] is not None:
            runs.robustness[number] = comparison.run(sources[number], SM_ATMPC)
    return runs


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


def run_comparison(
    comparison: Comparison,
    scenarios: list[str],
    controllers: list[str],
    out: Path,
    command: str,
) -> tuple[dict[str, dict[str, Any]], list[Path]]:
    """Runs every (scenario, controller) pair, writing each run's files
    as it ends (``runs/<scenario>/<controller>/``: an interrupted
    comparison keeps them), then the runs the figures need (their files
    too; ``comparison.figure_only`` names their scenarios), the figures,
    ``comparison.json`` and ``comparison.md``. Returns (metrics by
    scenario, the figures' scenarios included; figure paths)."""
    for scenario in scenarios:
        for controller in controllers:
            _save_run(comparison.run(scenario, controller), controller, out)
    names = list(comparison.results)  # by name (a file's too)
    figure_scenario = "nominal" if "nominal" in names else names[0]
    # A scenario file (a user's), or a shipped one of another arm than the
    # paper's (seven-joint): nothing else runs.
    paper = paper_scenario_names()
    own = any(source not in paper for source in scenarios)
    runs = figure_runs(comparison, figure_scenario, controllers, own)
    # What ran only for the figures is saved and reported like the rest.
    comparison.figure_only = [s for s in comparison.results if s not in names]
    for scenario in comparison.figure_only:
        for controller, result in comparison.results[scenario].items():
            _save_run(result, controller, out)
    figures = write_figures(runs, out)
    metrics = comparison.metrics(names + comparison.figure_only)
    write_comparison_report(metrics, command, out)
    return metrics, figures


def _save_run(result: SimulationResult, controller: str, out: Path) -> None:
    """One run's files: ``out/runs/<scenario>/<controller>/``."""
    write_run(
        result,
        out / "runs" / result.metrics["scenario"] / controller,
        figures=False,
    )
