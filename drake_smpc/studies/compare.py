"""``compare``: every controller on the named scenarios, with the same
parameters and seeds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from drake_smpc.closed_loop.simulation import (
    SimulationResult,
    simulate,
)
from drake_smpc.config.loading import load_scenario_source
from drake_smpc.config.params import ControllerParams

if TYPE_CHECKING:  # the CLI's bars; studies import no reporting
    from drake_smpc.reporting.progress import ProgressBar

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
