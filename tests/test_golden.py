"""Golden logs: 0.5 s of ``nominal`` per built-in controller (and SM-ATMPC
in the servo form), every deterministic array of ``log.npz`` equal bit for
bit to the committed one
(``tests/golden``, written by docs/experiments/golden_logs.py: rewrite them
only for a change meant to move the numbers, and say what moved)."""

import runpy
from pathlib import Path

import numpy as np
import pytest

from drake_smpc.closed_loop.logs import split_timing
from drake_smpc.closed_loop.registry import BUILT_IN

GOLDEN = Path(__file__).resolve().parent / "golden"
SCRIPT = GOLDEN.parents[1] / "docs" / "experiments" / "golden_logs.py"


def _assert_golden(name: str, logs: dict[str, np.ndarray]) -> None:
    with np.load(GOLDEN / f"{name}.npz") as golden:
        assert sorted(golden.files) == sorted(logs)
        for key in golden.files:
            expected, actual = golden[key], logs[key]
            difference = (
                np.nanmax(np.abs(expected - actual))
                if expected.shape == actual.shape
                else "shapes differ"
            )
            assert np.array_equal(expected, actual, equal_nan=True), (
                f"{name} {key}: largest difference {difference}"
            )


@pytest.mark.parametrize("controller", [entry.name for entry in BUILT_IN])
def test_the_logs_equal_the_golden_ones_bit_for_bit(
    controller, short_nominal_run
):
    logs, _ = split_timing(short_nominal_run(controller).logs)
    _assert_golden(controller, logs)


def test_the_servo_forms_logs_equal_the_golden_ones_bit_for_bit():
    script = runpy.run_path(str(SCRIPT))
    logs = script["golden_logs"]("sm-atmpc", servo=True)
    _assert_golden(script["SERVO_GOLDEN"], logs)


def test_the_script_writes_what_the_golden_files_hold():
    """docs/experiments/golden_logs.py reproduces a golden file (PD, the
    cheapest run)."""
    logs = runpy.run_path(str(SCRIPT))["golden_logs"]("pd")
    with np.load(GOLDEN / "pd.npz") as golden:
        assert sorted(golden.files) == sorted(logs)
        for key in golden.files:
            assert np.array_equal(golden[key], logs[key], equal_nan=True)
