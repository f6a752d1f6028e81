"""The run-file API Python users and the CLI share (``write_run``)."""

import json
import subprocess
import sys

import numpy as np

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario, scenario_controller_params
from drake_smpc.reporting.run_files import write_run


def test_write_run_writes_the_cli_files_and_removes_stale_timing(tmp_path):
    scenario = load_scenario("nominal")
    params = scenario_controller_params(scenario)
    (tmp_path / "solver_timing.npz").write_bytes(b"from an earlier run")
    result = simulate(scenario, params, duration_s=0.2, controller="pd")
    written = write_run(result, tmp_path)
    names = sorted(path.name for path in written)
    assert names == ["log.npz", "metrics.json", "tracking.png"]
    svg = write_run(result, tmp_path, figure_formats=("png", "svg"))
    assert (tmp_path / "tracking.svg") in svg
    assert (tmp_path / "tracking.svg").read_text().startswith("<?xml")
    write_run(result, tmp_path, figures=False)  # no stale figure stays
    assert not list(tmp_path.glob("tracking.*"))
    assert not (tmp_path / "solver_timing.npz").exists()
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["controller"] == "pd"
    with np.load(tmp_path / "log.npz") as log:
        np.testing.assert_array_equal(log["q"], result.logs["q"])
    assert not list(tmp_path.glob(".tmp-*"))


def test_importing_plotting_keeps_the_users_backend():
    code = (
        "import matplotlib; matplotlib.use('svg'); "
        "import drake_smpc.reporting.plots, drake_smpc.reporting.run_files; "
        "print(matplotlib.get_backend())"
    )
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert completed.stdout.strip() == "svg"
