"""Where one closed-loop run's wall time goes, measured inside the loop.

Wraps the Python callbacks of the SM-ATMPC block with wall clocks, runs the
scenario once untimed and once timed (loggers and divergence monitor off,
so the remainder is Drake's C++: plant, firmware gravity model, adder,
integrator, events), and prints each block's total and per-call cost next
to the same scenario under Drake's C++ InverseDynamicsController (whose
wall time includes the Python reference trajectory it reads at every
evaluation). The wrappers cost ~1 µs per call.

    .venv/bin/python docs/experiments/time_budget.py [SCENARIO ...]
"""

import os
import sys
import time
from collections import defaultdict

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.registry import COMPUTED_TORQUE
from drake_smpc.closed_loop.simulation import make_simulator
from drake_smpc.config.loading import controller_params_for, load_scenario
from drake_smpc.studies.bench.measure import machine_speed
from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)
from drake_smpc.systems.mpc.qp import NominalMpcQp
from drake_smpc.systems.mpc.system import NominalMpc

# (class, method, label): the Python work of one run, outermost first.
TIMED = (
    (NominalMpc, "_solve_step", "MPC update (every 10 ms)"),
    (NominalMpc, "preview", "  of which: reference preview"),
    (NominalMpcQp, "solve", "  of which: OsqpSolver.Solve"),
    (
        NodeAdaptiveAuxiliaryController,
        "_calc_actuation",
        "auxiliary law + actuation output",
    ),
    (
        NodeAdaptiveAuxiliaryController,
        "DoCalcTimeDerivatives",
        "auxiliary weight derivatives",
    ),
    (NodeAdaptiveAuxiliaryController, "_grow_nodes", "node growth test"),
)
OUTERMOST = ("_solve_step", "_calc_actuation", "DoCalcTimeDerivatives",
             "_grow_nodes")  # fmt: skip


def _wrap(totals, counts, cls, name):
    method = getattr(cls, name)

    def timed(self, *arguments):
        start = time.perf_counter()
        result = method(self, *arguments)
        totals[name] += time.perf_counter() - start
        counts[name] += 1
        return result

    setattr(cls, name, timed)


def _run(scenario, controller=None, on_start=None) -> tuple[float, int, int]:
    """One timed run after an untimed 0.5 s one; ``on_start`` is called
    between them."""
    closed_loop = build_closed_loop(
        scenario,
        controller_params_for(scenario),
        controller=controller,
        loggers=False,
    )
    config = scenario.chosen_simulator_config()
    make_simulator(closed_loop, config).AdvanceTo(0.5)
    if on_start is not None:
        on_start()
    simulator = make_simulator(closed_loop, config)
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration_s)
    wall = time.perf_counter() - start
    integrator = simulator.get_integrator()
    return (
        wall,
        integrator.get_num_steps_taken(),
        integrator.get_num_derivative_evaluations(),
    )


# DRAKE_SMPC_EXPERIMENT_SMOKE=1: a few seconds, for tests/test_experiments.py.
SMOKE = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"


def budget(name: str) -> None:
    scenario = load_scenario(name)
    if SMOKE:
        scenario.duration_s = 0.2
    ctc_wall, ctc_steps, ctc_evaluations = _run(scenario, COMPUTED_TORQUE)
    totals, counts = defaultdict(float), defaultdict(int)
    originals = [(cls, name, getattr(cls, name)) for cls, name, _ in TIMED]
    for cls, method, _ in TIMED:
        _wrap(totals, counts, cls, method)
    def reset() -> None:
        totals.clear()
        counts.clear()

    try:
        wall, steps, evaluations = _run(scenario, on_start=reset)
    finally:
        for cls, method, original in originals:
            setattr(cls, method, original)
    print(
        f"\n{name}: {scenario.duration_s:g} s simulated in {wall:.3f} s "
        f"({scenario.duration_s / wall:.1f}x real time), {steps} steps, "
        f"{evaluations} derivative evaluations"
    )
    for _, method, label in TIMED:
        calls = max(counts[method], 1)
        print(
            f"  {label:36s} {totals[method]:6.3f} s  {counts[method]:6d} "
            f"calls  {totals[method] / calls * 1e6:6.1f} µs each"
        )
    python = sum(totals[method] for method in OUTERMOST)
    rest = wall - python
    print(
        f"  {'Drake C++ (plant, integrator, ...)':36s} {rest:6.3f} s  "
        f"{evaluations:6d} evals  {rest / evaluations * 1e6:6.1f} µs each"
    )
    print(
        f"  computed-torque loop, same scenario:  {ctc_wall:6.3f} s  "
        f"{ctc_steps} steps, {ctc_evaluations} evaluations "
        f"({ctc_wall / ctc_evaluations * 1e6:.1f} µs each)"
    )


if __name__ == "__main__":
    speed = machine_speed()
    print(
        f"machine speed (as in drake-smpc bench): plant derivative "
        f"{speed['plant_derivative_s'] * 1e6:.1f} µs, numpy call "
        f"{speed['numpy_expression_s'] * 1e6:.1f} µs"
    )
    for scenario_name in sys.argv[1:] or ["nominal", "disturbance"]:
        budget(scenario_name)
