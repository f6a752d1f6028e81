"""A base for the Python LeafSystems that have no continuous state.

At every derivative evaluation a Diagram asks each of its subsystems for
its time derivatives. For a Python LeafSystem that does not override
``DoCalcTimeDerivatives``, pydrake's trampoline finds no Python override
and falls back to the C++ base through a raised and caught exception:
3.5–6 µs per call on the 2-core VMs, against under 0.5 µs for a Python
no-op (``docs/experiments/trampolines.py`` measures both). The closed
loop's discrete and direct-feedthrough blocks (the MPC, the PD baseline,
the encoder model, the reference's trajectory source) derive from this
class instead.
"""

from __future__ import annotations

from pydrake.systems.framework import Context, LeafSystem


class LeafSystemWithoutContinuousState(LeafSystem):
    """A ``LeafSystem`` that declares no continuous state; its (empty) time
    derivatives are computed by a Python no-op."""

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        """Nothing to compute: this system has no continuous state."""
