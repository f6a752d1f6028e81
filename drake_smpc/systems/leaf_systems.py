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


def first_tick(context: Context, period_s: float) -> bool:
    """The periodic update at t = 0, which the sampled-data blocks skip
    (docs/method.md §15): their state then holds what initialization set
    (the first sample, x̄(0)), and their first step is over [0, T]. (Every
    servo-rate event has offset 0: Drake computes offset + k·period, and an
    offset of T would put some ticks an ulp away from the others'.)"""
    return context.get_time() < 0.5 * period_s


class LeafSystemWithoutContinuousState(LeafSystem):
    """A ``LeafSystem`` that declares no continuous state; its (empty) time
    derivatives are computed by a Python no-op."""

    def DoCalcTimeDerivatives(self, context: Context, derivatives) -> None:
        """Nothing to compute: this system has no continuous state."""
