"""Does the inertia the B̂ network learns follow the arm's real inertia?

The identifier's fast root is λ_max L, λ the eigenvalues of M(q)⁻¹ M̂
(docs/method.md §14.2, §14.5). A gain K = L B̂(q) that followed the
*learned* inertia B̂(q) = M̂ + B_net(q) would slow that root only if B̂
moved from M̂ towards M. This script runs a scenario (or a draw of the
constraint study) and prints, at each time asked for, ‖B_net‖ against
‖M̂‖ and the eigenvalues of M⁻¹M̂ and of M⁻¹ sym(B̂), with M the real
arm's mass matrix at the measured q, and the fast root λ_max L each gives.

B̂(q) is ``NodeAdaptiveAuxiliaryController.learned_inertia``: the matrix
that (48'') multiplies q̄̈ by.

    .venv/bin/python docs/experiments/learned_inertia.py \
        [SCENARIO | draw:SEED:INDEX] [TIME ...]
"""

import os
import sys
from pathlib import Path

import numpy as np

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.simulation import make_simulator
from drake_smpc.config.loading import controller_params_for, load_scenario
from drake_smpc.studies.sweep.draws import load_draw_model
from drake_smpc.studies.sweep.run import _drawn_scenario
from drake_smpc.studies.sweep.specs import draw_runs

STUDY = Path(__file__).resolve().parent / "constraint-study.yaml"
TIMES = (0.3, 1.0, 2.0, 4.0, 7.0, 10.0)
SMOKE_TIMES = (0.05, 0.1)


def scenario_named(name: str):
    """A named scenario, or ``draw:SEED:INDEX`` of the constraint study
    (as docs/experiments/constraint_study.py and tests/test_constraints.py
    draw it)."""
    if not name.startswith("draw:"):
        return load_scenario(name)
    _, seed, index = name.split(":")
    specs = draw_runs(
        str(STUDY),
        int(index) + 1,
        int(seed),
        ["sm-atmpc"],
        load_draw_model("reference"),
    )
    return _drawn_scenario(specs[int(index)])


def main(arguments: list[str]) -> None:
    name = arguments[0] if arguments else "nominal"
    smoke = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
    times = [float(t) for t in arguments[1:]] or (
        SMOKE_TIMES if smoke else TIMES
    )
    scenario = scenario_named(name)
    params = controller_params_for(scenario)
    closed_loop = build_closed_loop(scenario, params)
    simulator = make_simulator(closed_loop, scenario.chosen_simulator_config())
    context = simulator.get_context()
    auxiliary, plant = closed_loop.auxiliary, closed_loop.plant
    gain = params.auxiliary.prediction_gain
    print(f"{name}: payload {scenario.plant.payload_kg:.2f} kg, L = {gain}")
    print("t [s] | ‖B_net‖ / ‖M̂‖ | eig M⁻¹M̂ | eig M⁻¹B̂ | λ_max L: M̂, B̂")
    for time in times:
        simulator.AdvanceTo(time)
        auxiliary_context = auxiliary.GetMyContextFromRoot(context)
        learned = auxiliary.learned_inertia(auxiliary_context)
        inertia = auxiliary.model_inertia(auxiliary_context)
        real = plant.CalcMassMatrix(plant.GetMyContextFromRoot(context))
        model = np.sort(np.linalg.eigvals(np.linalg.solve(real, inertia)).real)
        symmetric = 0.5 * (learned + learned.T)
        following = np.sort(
            np.linalg.eigvals(np.linalg.solve(real, symmetric)).real
        )
        share = np.linalg.norm(learned - inertia) / np.linalg.norm(inertia)
        print(
            f"{time:5.2f} | {share:.4f} | {np.round(model, 3)} | "
            f"{np.round(following, 3)} | {model[-1] * gain:.0f}, "
            f"{following[-1] * gain:.0f} 1/s"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
