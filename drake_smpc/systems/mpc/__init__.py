"""The sliding-mode nominal MPC (docs/method.md §3): the reference
preview (``preview.py``), the QP (``qp.py``) and its two costs
(``formulations.py``), and the LeafSystem that solves it (``system.py``).
"""

from drake_smpc.systems.mpc.formulations import ConstrainedMpcQp, SlidingModeQp
from drake_smpc.systems.mpc.preview import PreviewTable, ReferencePreview
from drake_smpc.systems.mpc.program import QpSolution
from drake_smpc.systems.mpc.qp import NominalMpcQp
from drake_smpc.systems.mpc.system import STATISTICS_FIELDS, NominalMpc

__all__ = [
    "STATISTICS_FIELDS",
    "ConstrainedMpcQp",
    "NominalMpc",
    "NominalMpcQp",
    "PreviewTable",
    "QpSolution",
    "ReferencePreview",
    "SlidingModeQp",
]
