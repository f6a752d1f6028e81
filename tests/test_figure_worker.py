"""The run figure drawn in a second process (reporting/figure_worker.py):
the same pixels as in one process, a failure reported and drawn here
instead, and the command's own process free of matplotlib."""

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from drake_smpc.config.joint_ranges import PositionRanges
from drake_smpc.errors import DrakeSmpcWarning
from drake_smpc.reporting.figure_worker import (
    FigureWorkerError,
    RunFigureWorker,
)
from drake_smpc.reporting.run_figure import plot_run
from drake_smpc.reporting.run_figure_layout import RunFigureLayout
from drake_smpc.reporting.run_files import run_figure_layout, write_run

LABELS = ["joint 2", "joint 4", "joint 6"]


def _logs(tube: bool, seed: int) -> dict[str, np.ndarray]:
    """A run's logs unlike the worker's stand-in: other sizes, a decaying
    error, noise."""
    rng = np.random.default_rng(seed)
    time = np.linspace(0.0, 4.0, 401)
    wave = np.vstack([np.sin(k * time) for k in (0.7, 1.3, 2.1)])
    error = 0.2 * np.exp(-5.0 * time) + 1e-4 * rng.standard_normal((3, 401))
    logs = {
        "time": time,
        "q_d": 1.2 * wave,
        "v_d": 0.9 * wave,
        "q": 1.2 * wave + error,
        "v": 0.9 * wave + 10 * error,
    }
    if tube:
        logs["q_nominal"] = logs["q_d"] + 0.5 * error
        logs["v_nominal"] = logs["v_d"]
        logs["deviation"] = np.vstack([error, 10 * error])
        logs["tube_radius"] = 3.0 * np.exp(-2.0 * time) + 0.02
    return logs


def _pixels(path) -> np.ndarray:
    return np.asarray(Image.open(path))


def test_the_worker_draws_what_one_process_draws(tmp_path):
    # one-sided ranges, and a continuous joint without position limits
    ranges = PositionRanges(
        lower=np.array([-2.9, -2.0, -np.inf]),
        upper=np.array([2.9, 2.5, np.inf]),
    )
    limits = np.array([2.0, 2.2, 2.6])
    runs = [
        ("tube", _logs(True, 1), None),
        ("diverged", _logs(True, 2), 3.1),  # the warm figure again
        ("after", _logs(True, 4), None),  # its stop line and title removed
        ("pd", _logs(False, 3), None),  # a layout it was not told
        ("pd again", _logs(False, 5), 1.0),  # on the axes made for "pd"
    ]
    with RunFigureWorker() as worker:
        worker.prepare(RunFigureLayout.of(runs[0][1]))
        for name, logs, diverged in runs:
            arguments = (ranges, limits, f"run {name}", LABELS)
            stem = name.replace(" ", "_")
            drawn = worker.draw(
                logs, *arguments, tmp_path / f"worker_{stem}", ("png",),
                diverged,
            )  # fmt: skip
            assert drawn == [tmp_path / f"worker_{stem}.png"]
            here = plot_run(
                logs, *arguments, tmp_path / f"here_{stem}", ("png",),
                diverged_at_s=diverged,
            )  # fmt: skip
            worker_pixels, here_pixels = _pixels(drawn[0]), _pixels(here[0])
            assert worker_pixels.shape == here_pixels.shape
            different = np.any(worker_pixels != here_pixels, axis=-1)
            assert not different.any(), (name, int(different.sum()))


def test_a_failed_worker_says_why_and_the_figure_is_drawn_here(
    short_nominal_run, tmp_path
):
    result = short_nominal_run("sm-atmpc")
    worker = RunFigureWorker()
    worker._process.kill()
    worker._process.wait()
    worker.prepare(run_figure_layout(result.closed_loop))  # no error yet
    with pytest.raises(FigureWorkerError, match="figure worker stopped"):
        worker.draw(result.logs, 1.0, np.ones(3), "t", LABELS,
                    tmp_path / "x", ("png",))  # fmt: skip
    with pytest.warns(DrakeSmpcWarning, match="drawing the figure in this"):
        written = write_run(result, tmp_path / "run", figure_worker=worker)
    worker.close()
    assert tmp_path / "run" / "tracking.png" in written
    assert _pixels(tmp_path / "run" / "tracking.png").shape[0] > 500


def test_the_layout_is_known_before_the_run(short_nominal_run):
    for controller, layout in (
        ("sm-atmpc", RunFigureLayout(3, True, True)),
        ("pd", RunFigureLayout(3, False, False)),
    ):
        result = short_nominal_run(controller)
        assert run_figure_layout(result.closed_loop) == layout
        assert RunFigureLayout.of(result.logs) == layout


def test_simulate_leaves_matplotlib_to_the_worker(tmp_path, imported_modules):
    # The command's process imports no matplotlib: the figure's import and
    # warm-up ran beside the simulation. The figure is still written.
    completed = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "drake_smpc", "simulate",
         "--scenario", "nominal", "--duration", "0.2", "--quiet", "--out",
         str(tmp_path / "run")],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    imported = imported_modules(completed.stderr)
    assert "drake_smpc.closed_loop.simulation" in imported
    assert not [name for name in imported if name.startswith("matplotlib")]
    assert "tracking.png" in completed.stdout
    assert _pixels(tmp_path / "run" / "tracking.png").shape[0] > 500


def test_a_worker_that_cannot_draw_says_why_and_goes_on(tmp_path):
    logs = _logs(True, 1)
    del logs["v"]  # the velocity panel has nothing to draw
    limits = np.full(3, 2.0)
    with RunFigureWorker() as worker:
        with pytest.raises(FigureWorkerError, match="KeyError: 'v'"):
            worker.draw(logs, limits, limits, "t", LABELS, tmp_path / "x",
                        ("png",))  # fmt: skip
        drawn = worker.draw(_logs(True, 2), limits, limits, "t", LABELS,
                            tmp_path / "y", ("png",))  # fmt: skip
    assert drawn == [tmp_path / "y.png"]
    assert not (tmp_path / "x.png").exists()


def test_a_worker_that_did_not_start_is_drawn_here(monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))
    worker = RunFigureWorker()
    worker.prepare(RunFigureLayout(3, True, True))
    with pytest.raises(FigureWorkerError, match="did not start"):
        worker.draw(_logs(True, 1), 2.0, np.ones(3), "t", LABELS,
                    tmp_path / "x", ("png",))  # fmt: skip
    worker.close()


def test_the_worker_imports_no_drake(imported_modules):
    # Its imports are on the figure's path when the run ends first: only
    # matplotlib and the figure's modules (PositionRanges' module without
    # the configuration's loaders, Drake's YAML or trajectories).
    completed = subprocess.run(
        [sys.executable, "-X", "importtime", "-m",
         "drake_smpc.reporting.figure_worker"],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, check=True,
    )  # fmt: skip
    imported = imported_modules(completed.stderr)
    assert "drake_smpc.reporting.run_figure" in imported
    assert "drake_smpc.config.joint_ranges" in imported
    assert not [name for name in imported if name.startswith("pydrake")]
