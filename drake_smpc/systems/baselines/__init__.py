"""The baselines of the paper's comparison (docs/method.md §7): PD, ANNC,
the CMPC variants and Drake's computed-torque controller. Each follows the
controller port contract (``systems/contract.py``), so the closed loop
swaps them by name.
"""

from drake_smpc.systems.baselines.annc import AdaptiveNnController
from drake_smpc.systems.baselines.computed_torque import (
    ComputedTorqueController,
)
from drake_smpc.systems.baselines.pd import PdController

__all__ = [
    "AdaptiveNnController",
    "ComputedTorqueController",
    "PdController",
]
