"""``drake-smpc results``: every table and figure the documentation quotes,
regenerated into one folder (docs/results/ in the repository), with the
command that reproduces each and an index.

The full setting is the documentation's: ``compare --scenario all`` (the paper's
Table 1 and Fig. 5–9), SM-ATMPC on every named scenario, the two 50-draw
sweeps, the 7-joint sweep, the user's-arm examples and the constraint
study (the sweep of
docs/experiments/constraint-study.yaml with the ``reference`` draw model,
seed 7). ``short`` runs each on a token size, so that a test can show the
command works from end to end.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drake_smpc.closed_loop.registry import SM_ATMPC, controller_names
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import (
    controller_params_for,
    load_scenario,
    load_scenario_source,
    paper_scenario_names,
    scenario_names,
)
from drake_smpc.config.scenario import ServoConfig
from drake_smpc.errors import ConfigError
from drake_smpc.io.files import write_text
from drake_smpc.reporting.results_index import results_index
from drake_smpc.reporting.tables import scenario_table
from drake_smpc.studies.compare import Comparison, run_comparison
from drake_smpc.studies.sweep.draws import load_draw_model
from drake_smpc.studies.sweep.specs import draw_runs
from drake_smpc.studies.sweep.study import run_sweep_study
from drake_smpc.studies.sweep.summary import sweep_description

REPOSITORY = Path(__file__).resolve().parents[2]
CONSTRAINT_STUDY = REPOSITORY / "docs" / "experiments" / "constraint-study.yaml"
SERVO_CONSTRAINT_STUDY = CONSTRAINT_STUDY.with_name(
    "constraint-study-servo.yaml"
)
EXAMPLES = REPOSITORY / "examples"
# The user's-arm examples (docs/guide/arms.md).
ARM_EXAMPLES = (
    "six_joint_arm.yaml",
    "six_joint_arm_all_joints.yaml",
    "panda_like_arm.yaml",
    "panda_like_arm_all_joints.yaml",
)


@dataclass(frozen=True)
class ResultsSize:
    """How much of each study ``results`` runs."""

    duration_s: float | None  # None: each scenario's own
    sweep_runs: int
    constraint_draws: int
    workers: int  # 0: the sweeps run in this process, without Dask
    scenarios: tuple[str, ...] | None  # None: every paper scenario
    controllers: tuple[str, ...] | None  # None: every controller


FULL = ResultsSize(None, 50, 200, 2, None, None)
SHORT = ResultsSize(0.2, 1, 1, 0, ("nominal",), (SM_ATMPC, "pd"))


def _git_commit() -> str:
    try:
        completed = subprocess.run(
            ["git", "-C", str(REPOSITORY), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return completed.stdout.strip()


def _comparison(out: Path, size: ResultsSize, command: str) -> Comparison:
    scenarios = list(size.scenarios or paper_scenario_names())
    params = controller_params_for(load_scenario(scenarios[0]))
    controllers = list(size.controllers or controller_names())
    comparison = Comparison(params, size.duration_s)
    run_comparison(
        comparison, scenarios, controllers, out / "comparison", command
    )
    return comparison


def _scenarios(out: Path, size: ResultsSize, comparison: Comparison) -> None:
    """SM-ATMPC on every named scenario; a run the comparison made with the
    scenario's own parameters is reused, not simulated again."""
    names = list(size.scenarios or scenario_names())
    rows: dict[str, dict[str, Any]] = {}
    for name in names:
        scenario = load_scenario(name)
        if controller_params_for(scenario) == comparison.params:
            result = comparison.run(name, SM_ATMPC)
        else:
            result = simulate(scenario, duration_s=size.duration_s)
        rows[name] = result.metrics
    write_text(out / "scenarios.md", scenario_table(rows, _SCENARIOS_COMMAND))


def _servo_scenarios(out: Path, size: ResultsSize) -> None:
    """SM-ATMPC on every named scenario in the servo form (``--servo``);
    ``noise`` with the plant's velocity sampled (its 2 % position noise is
    not an encoder's)."""
    rows = {}
    for name in size.scenarios or scenario_names():
        scenario = load_scenario(name)
        scenario.servo = ServoConfig(
            velocity="measured" if name == "noise" else "differentiated"
        )
        rows[name] = simulate(scenario, duration_s=size.duration_s).metrics
    write_text(
        out / "servo_scenarios.md",
        scenario_table(
            rows,
            _SERVO_SCENARIOS_COMMAND,
            "SM-ATMPC on every named scenario, sampled at 1 kHz with 1 ms "
            "latency",
        ),
    )


_SERVO_SCENARIOS_COMMAND = (
    "one `drake-smpc simulate --scenario NAME --servo --no-figures --out "
    "out/NAME` per named scenario (`noise` with `servo: {velocity: "
    "measured}` in its file)"
)


def _arms(out: Path, size: ResultsSize) -> None:
    """SM-ATMPC on the user's-arm examples (params/any-arm.yaml)."""
    rows = {}
    for name in ARM_EXAMPLES:
        scenario = load_scenario_source(str(EXAMPLES / name))
        rows[scenario.name] = simulate(
            scenario, duration_s=size.duration_s
        ).metrics
    write_text(
        out / "arms.md",
        scenario_table(
            rows,
            _ARMS_COMMAND,
            "SM-ATMPC on a user's arm (params/any-arm.yaml)",
        ),
    )


_ARMS_COMMAND = (
    "one `drake-smpc simulate --config examples/FILE.yaml --no-figures "
    "--out out/FILE` per example"
)

_SCENARIOS_COMMAND = (
    "one `drake-smpc simulate --scenario NAME --no-figures --out out/NAME`"
    " per named scenario"
)


def _sweep(
    out: Path,
    source: str,
    uncertainty: str,
    runs: int,
    seed: int,
    controllers: list[str] | None,
    size: ResultsSize,
    command: str,
    progress: Callable[[int, int, str], None] | None,
) -> None:
    scenario = load_scenario_source(source)
    chosen = controllers or list(size.controllers or controller_names())
    model = load_draw_model(uncertainty)
    # A scenario file is recorded by its path in the repository, so that
    # the committed sweep.json matches a rerun in any checkout.
    recorded = source
    if Path(source).is_absolute() and Path(source).is_relative_to(REPOSITORY):
        recorded = str(Path(source).relative_to(REPOSITORY))
    description = sweep_description(
        recorded, runs, seed, chosen, size.duration_s, model
    )
    specs = draw_runs(source, runs, seed, chosen, model, size.duration_s)
    run_sweep_study(
        specs,
        description,
        out,
        command,
        f"{runs} draws of the '{uncertainty}' model, scenario "
        f"'{scenario.name}'",
        workers=size.workers,
        progress=progress,
    )


def _servo_results(out: Path, size: ResultsSize, commands, progress) -> None:
    """The named scenarios and the constraint study at 1 kHz, 1 ms."""
    _servo_scenarios(out, size)
    _sweep(
        out / "constraint_study_servo",
        str(SERVO_CONSTRAINT_STUDY),
        "reference",
        size.constraint_draws,
        7,
        [SM_ATMPC, "cmpc"],
        size,
        commands["constraint_study_servo"],
        progress("constraint_study_servo"),
    )


def _commands(out: Path, size: ResultsSize) -> dict[str, str]:
    """The command that reproduces each study, by folder."""
    duration = (
        "" if size.duration_s is None else f" --duration {size.duration_s:g}"
    )
    runs = size.sweep_runs
    commands = {
        "comparison": f"drake-smpc compare --scenario all{duration} "
        f"--out {out}/comparison",
        "sweep_full": f"drake-smpc sweep --runs {runs} --controller all"
        f"{duration} --out {out}/sweep_full",
        "sweep_mass": f"drake-smpc sweep --runs {runs} --uncertainty mass "
        f"--controller all{duration} --out {out}/sweep_mass",
        "sweep_seven_joint": f"drake-smpc sweep --scenario seven-joint "
        f"--runs {runs}{duration} --out {out}/sweep_seven_joint",
        "constraint_study": "drake-smpc sweep --config "
        "docs/experiments/constraint-study.yaml --uncertainty reference "
        f"--runs {size.constraint_draws} --seed 7 --controller "
        f"sm-atmpc,cmpc{duration} --out {out}/constraint_study",
        "constraint_study_servo": "drake-smpc sweep --config "
        "docs/experiments/constraint-study-servo.yaml --uncertainty "
        f"reference --runs {size.constraint_draws} --seed 7 --controller "
        f"sm-atmpc,cmpc{duration} --out {out}/constraint_study_servo",
    }
    return commands


def regenerate_results(
    out: Path,
    short: bool = False,
    progress: Callable[[str], Callable[[int, int, str], None] | None]
    | None = None,
) -> list[Path]:
    """Writes every study into ``out`` and ``out/index.md``; returns the
    index's path and the folders. ``progress(label)`` may give each sweep
    its progress callback."""
    if not CONSTRAINT_STUDY.is_file():
        raise ConfigError(
            "results needs the repository's "
            "docs/experiments/constraint-study.yaml (run it from a source "
            "checkout)"
        )
    size = SHORT if short else FULL
    runs = size.sweep_runs
    commands = _commands(out, size)
    progress = progress or (lambda label: None)
    comparison = _comparison(out, size, commands["comparison"])
    _scenarios(out, size, comparison)
    for label, uncertainty in (("sweep_full", "full"), ("sweep_mass", "mass")):
        _sweep(
            out / label,
            "nominal",
            uncertainty,
            runs,
            0,
            None,
            size,
            commands[label],
            progress(label),
        )
    _sweep(
        out / "sweep_seven_joint",
        "seven-joint",
        "full",
        runs,
        0,
        [SM_ATMPC],
        size,
        commands["sweep_seven_joint"],
        progress("sweep_seven_joint"),
    )
    _arms(out, size)
    _sweep(
        out / "constraint_study",
        str(CONSTRAINT_STUDY),
        "reference",
        size.constraint_draws,
        7,
        [SM_ATMPC, "cmpc"],
        size,
        commands["constraint_study"],
        progress("constraint_study"),
    )
    _servo_results(out, size, commands, progress)
    index = out / "index.md"
    command = f"drake-smpc results{' --short' if short else ''}"
    rows = _index_rows(commands, runs)
    write_text(index, results_index(rows, command, _git_commit()))
    return [
        index,
        out / "arms.md",
        out / "servo_scenarios.md",
        *(out / name for name in commands),
    ]


def _index_rows(
    commands: dict[str, str], runs: int
) -> list[tuple[str, str, str]]:
    """(what, file, command) of every study, for the index."""
    return [
        (
            "the paper's Table 1 and Fig. 5–9",
            "comparison/comparison.md",
            f"`{commands['comparison']}`",
        ),
        (
            "SM-ATMPC on every named scenario",
            "scenarios.md",
            _SCENARIOS_COMMAND,
        ),
        (
            f"{runs} draws of the full uncertainty model",
            "sweep_full/summary.md",
            f"`{commands['sweep_full']}`",
        ),
        (
            f"{runs} draws of the mass model",
            "sweep_mass/summary.md",
            f"`{commands['sweep_mass']}`",
        ),
        (
            f"{runs} draws of the full model on the 7-joint arm (SM-ATMPC)",
            "sweep_seven_joint/summary.md",
            f"`{commands['sweep_seven_joint']}`",
        ),
        (
            'SM-ATMPC on a user\'s arm (the guide, "Bring your own arm")',
            "arms.md",
            _ARMS_COMMAND,
        ),
        (
            "the constraint study (docs/method.md §14.5)",
            "constraint_study/summary.md",
            f"`{commands['constraint_study']}`",
        ),
        (
            "SM-ATMPC on every named scenario at 1 kHz, 1 ms latency "
            "(docs/method.md §15)",
            "servo_scenarios.md",
            _SERVO_SCENARIOS_COMMAND,
        ),
        (
            "the constraint study at 1 kHz, 1 ms latency",
            "constraint_study_servo/summary.md",
            f"`{commands['constraint_study_servo']}`",
        ),
    ]
