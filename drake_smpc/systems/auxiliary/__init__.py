"""The node-adaptive RBF auxiliary (tube) controller (docs/method.md
§4–§5): its LeafSystem (``controller.py``), what it is built from
(``law_setup.py``), its compiled law (``law.py``) and its networks
(``rbf.py``).
"""

from drake_smpc.systems.auxiliary.controller import (
    NodeAdaptiveAuxiliaryController,
)

__all__ = ["NodeAdaptiveAuxiliaryController"]
