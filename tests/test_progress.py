"""Progress over simulated time."""

import io

import numpy as np

from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario
from drake_smpc.reporting.progress import ProgressBar


def test_progress_bar_draws_only_when_enabled():
    stream = io.StringIO()
    bar = ProgressBar(2.0, "sm-atmpc", enabled=True, stream=stream)
    bar.update(2.0)
    bar.close()
    assert "[" + "#" * 30 + "]" in stream.getvalue()
    assert " 2.00/2.00 s simulated" in stream.getvalue()
    quiet = io.StringIO()
    silent = ProgressBar(2.0, "x", enabled=False, stream=quiet)
    silent.update(1.0)
    silent.close()
    assert quiet.getvalue() == "" and silent.callback is None


def test_progress_callback_does_not_change_the_run():
    times = []
    watched = simulate(
        load_scenario("nominal"), duration_s=0.5, progress=times.append
    )
    plain = simulate(load_scenario("nominal"), duration_s=0.5)
    assert times == sorted(times) and times[-1] == 0.5
    np.testing.assert_array_equal(watched.logs["q"], plain.logs["q"])
    np.testing.assert_array_equal(
        watched.logs["actuation"], plain.logs["actuation"]
    )


def test_progress_bar_counts_runs_with_an_eta():
    stream = io.StringIO()
    bar = ProgressBar(4, "sweep", enabled=True, stream=stream, unit="runs")
    for done, name in enumerate(["a", "b", "c", "d"], start=1):
        bar.update(done, name)
    bar.close()
    drawn = stream.getvalue().split("\r")
    assert len(drawn) == 5  # every run is drawn
    assert "2/4 runs" in drawn[2] and "ETA" in drawn[2]
    assert "last b" in drawn[2]
    assert "[" + "#" * 30 + "] 4/4 runs" in drawn[4]
