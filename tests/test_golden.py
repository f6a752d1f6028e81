"""Golden logs: 0.5 s of ``nominal`` per built-in controller, every
deterministic array of ``log.npz`` equal bit for bit to the committed one
(``tests/golden``, written by docs/experiments/golden_logs.py: rewrite them
only for a change meant to move the numbers, and say what moved)."""

from pathlib import Path

import numpy as np
import pytest

from drake_smpc.closed_loop.logs import split_timing
from drake_smpc.closed_loop.registry import BUILT_IN

GOLDEN = Path(__file__).resolve().parent / "golden"


@pytest.mark.parametrize("controller", [entry.name for entry in BUILT_IN])
def test_the_logs_equal_the_golden_ones_bit_for_bit(
    controller, short_nominal_run
):
    logs, _ = split_timing(short_nominal_run(controller).logs)
    with np.load(GOLDEN / f"{controller}.npz") as golden:
        assert sorted(golden.files) == sorted(logs)
        for key in golden.files:
            expected, actual = golden[key], logs[key]
            difference = (
                np.nanmax(np.abs(expected - actual))
                if expected.shape == actual.shape
                else "shapes differ"
            )
            assert np.array_equal(expected, actual, equal_nan=True), (
                f"{controller} {key}: largest difference {difference}"
            )
