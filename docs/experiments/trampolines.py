"""What a Python LeafSystem without continuous state costs per derivative
evaluation, with and without a ``DoCalcTimeDerivatives`` override
(``drake_smpc/leaf_systems.py``).

A Diagram asks every subsystem for its time derivatives at every
evaluation. Without a Python override, pydrake's trampoline falls back to
the C++ base through a raised and caught exception.

    .venv/bin/python docs/experiments/trampolines.py
"""

import os
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LinearSystem

from drake_smpc.systems.leaf_systems import LeafSystemWithoutContinuousState

SYSTEMS = 3
# DRAKE_SMPC_EXPERIMENT_SMOKE=1: a few seconds, for tests/test_experiments.py.
SMOKE = os.environ.get("DRAKE_SMPC_EXPERIMENT_SMOKE") == "1"
EVALUATIONS = 200 if SMOKE else 20000


class Plain(LeafSystem):
    def __init__(self) -> None:
        super().__init__()
        self.DeclareDiscreteState(3)


class WithOverride(LeafSystemWithoutContinuousState):
    def __init__(self) -> None:
        super().__init__()
        self.DeclareDiscreteState(3)


def cost_per_system(system_class: type) -> float:
    """µs per derivative evaluation and per stateless system."""
    builder = DiagramBuilder()
    for _ in range(SYSTEMS):
        builder.AddSystem(system_class())
    dynamics = builder.AddSystem(
        LinearSystem(-np.eye(3), np.eye(3), np.eye(3), np.zeros((3, 3)))
    )
    builder.ExportInput(dynamics.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.get_input_port().FixValue(context, np.zeros(3))
    derivatives = diagram.AllocateTimeDerivatives()
    start = time.perf_counter()
    for _ in range(EVALUATIONS):
        diagram.CalcTimeDerivatives(context, derivatives)
    return (time.perf_counter() - start) / EVALUATIONS / SYSTEMS * 1e6


def main() -> None:
    for system_class in (Plain, WithOverride):
        print(
            f"{system_class.__name__:>12}: "
            f"{cost_per_system(system_class):5.2f} µs per evaluation and "
            "system (includes a share of the C++ LinearSystem's cost)"
        )


if __name__ == "__main__":
    main()
