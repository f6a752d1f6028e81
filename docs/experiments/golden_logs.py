"""Writes the golden logs ``tests/test_golden.py`` compares bit for bit:
every built-in controller on ``nominal`` for 0.5 s, and SM-ATMPC in the
servo form (1 kHz, 1 ms latency; ``sm-atmpc-servo.npz``), the
deterministic arrays of ``log.npz``.

    .venv/bin/python docs/experiments/golden_logs.py [OUT_DIR]

(default ``tests/golden``). Rewrite them only for a change that is meant
to move the numbers, and say in the commit what moved and why
(``docs/experiments/log_identity.py drift`` measures it); a machine whose
floating point differs fails the comparison too, which is worth knowing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

GOLDEN_SCENARIO = "nominal"
GOLDEN_DURATION_S = 0.5
GOLDEN_DIRECTORY = Path(__file__).resolve().parents[2] / "tests" / "golden"


SERVO_GOLDEN = "sm-atmpc-servo"


def golden_logs(controller: str, servo: bool = False) -> dict[str, np.ndarray]:
    """The deterministic logs of ``controller`` on the golden run (in the
    servo form: ``ServoConfig()``'s 1 kHz, 1 ms latency)."""
    from drake_smpc.closed_loop.logs import split_timing
    from drake_smpc.closed_loop.simulation import simulate
    from drake_smpc.config.loading import load_scenario
    from drake_smpc.config.scenario import ServoConfig

    scenario = load_scenario(GOLDEN_SCENARIO)
    if servo:
        scenario.servo = ServoConfig()
    result = simulate(
        scenario, duration_s=GOLDEN_DURATION_S, controller=controller
    )
    return split_timing(result.logs)[0]


def main(out: Path) -> None:
    from drake_smpc.closed_loop.registry import BUILT_IN

    out.mkdir(parents=True, exist_ok=True)
    for entry in BUILT_IN:
        np.savez_compressed(
            out / f"{entry.name}.npz", **golden_logs(entry.name)
        )
        print(f"wrote {out / entry.name}.npz")
    servo = golden_logs("sm-atmpc", servo=True)
    np.savez_compressed(out / f"{SERVO_GOLDEN}.npz", **servo)
    print(f"wrote {out / SERVO_GOLDEN}.npz")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else GOLDEN_DIRECTORY)
