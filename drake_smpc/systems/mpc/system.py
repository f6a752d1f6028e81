"""``NominalMpc``: the LeafSystem that solves the MPC's QP every Δt with
``OsqpSolver`` and holds the result (zero-order hold) for the HOFA model
and the auxiliary controller.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import Value
from pydrake.systems.framework import Context, DiscreteValues

from drake_smpc.errors import ConfigError
from drake_smpc.systems.checks import require_finite
from drake_smpc.systems.leaf_systems import (
    LeafSystemWithoutContinuousState,
    first_tick,
)
from drake_smpc.systems.mpc.preview import PreviewTable, ReferencePreview
from drake_smpc.systems.mpc.qp import NominalMpcQp

# Layout of the solver_statistics output port (and state).
STATISTICS_FIELDS = (
    "success",
    "iterations",
    "failures_total",
    "backup_solves_total",
)
SolverStatistics = namedview("SolverStatistics", STATISTICS_FIELDS)


class SolveTimes:
    """The wall-clock side channel of a ``NominalMpc``: one entry per
    solve (its time t_k, the whole solve's wall time and OSQP's own
    ``solve_time``, in s). Wall times differ from run to run, so they are
    kept out of the Context (whose state is then reproducible); ``simulate``
    clears this before a run and reads it after, and so does the bench.
    It belongs to the system, not to a Context: runs that share a system
    at the same time share it too."""

    def __init__(self) -> None:
        self._entries: list[tuple[float, float, float]] = []

    def clear(self) -> None:
        self._entries.clear()

    def record(self, time: float, solve_s: float, osqp_solve_s: float) -> None:
        self._entries.append((time, solve_s, osqp_solve_s))

    def __len__(self) -> int:
        return len(self._entries)

    def arrays(self) -> dict[str, np.ndarray]:
        """``time``, ``solve_time_s`` and ``osqp_solve_time_s``, one
        sample per solve."""
        table = np.array(self._entries, dtype=float).reshape(-1, 3)
        return {
            "time": table[:, 0],
            "solve_time_s": table[:, 1],
            "osqp_solve_time_s": table[:, 2],
        }


class NominalMpc(LeafSystemWithoutContinuousState):
    """Nominal MPC solved every Δt (docs/method.md §3): the sliding-mode MPC
    with a ``SlidingModeQp``, the CMPC baselines with a ``ConstrainedMpcQp``.

    At t_k = kΔt it reads the nominal state, previews the reference over
    T = NΔt, updates the QP in place and solves it with OSQP (warm-started
    from the shifted previous solution). It applies u_0 until t_{k+1}. A
    program OSQP does not solve is solved again with Clarabel
    (``mpc.backup_solver``). If that fails too it applies the QP's
    projected terminal controller (19)
    and updates the virtual state ϑ ← Φϑ + ΓΔτ (recursive-feasibility
    fallback, §3.3–3.5); after a successful solve ϑ = 0 (Remark 1).

    Inputs:
        nominal_state: x̄ = [q̄; q̄̇], size 2n [rad, rad/s].
        reference_trajectory: q_d(t) as a Drake ``Trajectory`` (abstract,
            n rows [rad]; derivatives up to 2 are previewed).
    Outputs:
        nominal_input: τ̄ held since the last solve, size n [rad/s²].
        solver_statistics: [success (0/1), OSQP iterations, failures so
            far, backup-solver solves so far], size 4 (``SolverStatistics``
            names them).
    State (discrete, updated every Δt):
        τ̄ (n), warm start U (nN), virtual state ϑ (2n), statistics (4);
        with ``solve_ahead_s`` also the solution waiting for its tick,
        [τ̄; statistics] (n + 4). The solves' wall times are no state: they
        go to ``solve_times``.

    Solving ahead (``solve_ahead_s`` = a > 0, the sampled form's
    ``servo.mpc_solve: between_ticks``, docs/method.md §15): the QP of
    t_k is solved at t_k − a, between two servo ticks, and its τ̄ takes
    effect at t_k (t = 0 is still solved at its tick). The QP reads only
    the nominal model and the reference, so it is the same QP when
    ``nominal_state`` is x̄(t_k) predicted at t_k − a (the sampled model's
    ``state_at_tick``, exact: the model is deterministic between ticks)
    and the preview starts at t_k: τ̄ is the same, bit for bit, and a
    served tick no longer waits for the solve.
    """

    def __init__(
        self,
        qp: NominalMpcQp,
        a0: np.ndarray,
        a1: np.ndarray,
        solve_ahead_s: float = 0.0,
    ) -> None:
        super().__init__()
        if not 0.0 <= solve_ahead_s < qp.period_s:
            raise ConfigError(
                f"solve_ahead_s ({solve_ahead_s:g}) must be in [0, the MPC's "
                f"period {qp.period_s:g} s)"
            )
        self._qp = qp
        self._solve_ahead = solve_ahead_s
        self._a0 = np.asarray(a0, dtype=float)
        self._a1 = np.asarray(a1, dtype=float)
        self.solve_times = SolveTimes()
        self._previews = PreviewTable(
            qp.period_s, qp.num_steps, self._a0, self._a1
        )
        n = qp.num_joints
        self._nominal_state_port = self.DeclareVectorInputPort(
            "nominal_state", 2 * n
        )
        self._reference_port = self.DeclareAbstractInputPort(
            "reference_trajectory", Value[object]()
        )
        self._input_index = self.DeclareDiscreteState(n)
        self._warm_start_index = self.DeclareDiscreteState(qp.num_inputs)
        self._virtual_state_index = self.DeclareDiscreteState(2 * n)
        self._statistics_index = self.DeclareDiscreteState(
            len(STATISTICS_FIELDS)
        )
        if solve_ahead_s == 0.0:
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=qp.period_s, offset_sec=0.0, update=self._solve_step
            )
        else:
            self._pending_index = self.DeclareDiscreteState(
                n + len(STATISTICS_FIELDS)
            )
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=qp.period_s,
                offset_sec=qp.period_s - solve_ahead_s,
                update=self._solve_ahead_step,
            )
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=qp.period_s,
                offset_sec=0.0,
                update=self._take_solution_step,
            )
        self.DeclareStateOutputPort("nominal_input", self._input_index)
        self.DeclareStateOutputPort("solver_statistics", self._statistics_index)

    @property
    def qp(self) -> NominalMpcQp:
        return self._qp

    @property
    def solve_ahead_s(self) -> float:
        """How long before its tick each QP is solved [s] (0: at it)."""
        return self._solve_ahead

    def preview(
        self, context: Context, time: float | None = None
    ) -> ReferencePreview:
        """The reference input over the horizon starting at ``time``
        (default: the context's time)."""
        return self._previews.preview(
            self._reference_port.Eval(context),
            context.get_time() if time is None else time,
        )

    def _solve_step(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """The QP of this tick, its τ̄ applied now."""
        applied, statistics = self._solve(
            context, discrete_state, context.get_time()
        )
        discrete_state.set_value(self._input_index, applied)
        discrete_state.set_value(self._statistics_index, statistics)

    def _solve_ahead_step(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """The QP of the next tick t_k = now + ``solve_ahead_s``; its τ̄
        and statistics wait in the pending state."""
        period = self._qp.period_s
        tick = round((context.get_time() + self._solve_ahead) / period)
        applied, statistics = self._solve(
            context, discrete_state, tick * period
        )
        discrete_state.set_value(
            self._pending_index, np.concatenate([applied, statistics])
        )

    def _take_solution_step(
        self, context: Context, discrete_state: DiscreteValues
    ) -> None:
        """At t = 0 the first QP, solved here (nothing came before); at
        every later tick the solution solved ahead for it."""
        if first_tick(context, self._qp.period_s):
            self._solve_step(context, discrete_state)
            return
        pending = context.get_discrete_state(self._pending_index).value()
        n = self._qp.num_joints
        discrete_state.set_value(self._input_index, pending[:n])
        discrete_state.set_value(self._statistics_index, pending[n:])

    def _solve(
        self, context: Context, discrete_state: DiscreteValues, time: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solves the QP of tick ``time`` from the ``nominal_state``
        input; writes the warm start and ϑ and returns (τ̄, statistics)."""
        nominal_state = require_finite(
            self._nominal_state_port.Eval(context), "nominal_state", "mpc"
        )
        virtual_state = context.get_discrete_state(
            self._virtual_state_index
        ).value()
        warm_start = context.get_discrete_state(self._warm_start_index).value()
        statistics = SolverStatistics(
            context.get_discrete_state(self._statistics_index).value()
        )
        failures = statistics.failures_total
        backups = statistics.backup_solves_total
        reference = self.preview(context, time)
        applied = context.get_discrete_state(self._input_index).value()
        self._qp.update(nominal_state, virtual_state, reference, applied)
        solution = self._qp.solve(warm_start)
        n = self._qp.num_joints
        if solution.success:
            applied = solution.inputs[:n]
            next_virtual_state = np.zeros_like(virtual_state)
            next_warm_start = np.concatenate(
                [solution.inputs[n:], solution.inputs[-n:]]
            )
        else:
            applied, correction = self._qp.terminal_control(
                nominal_state, virtual_state, reference
            )
            next_virtual_state = (
                self._qp.phi @ virtual_state + self._qp.gamma @ correction
            )
            next_warm_start = np.tile(applied, self._qp.num_steps)
            failures += 1
        discrete_state.set_value(self._warm_start_index, next_warm_start)
        discrete_state.set_value(self._virtual_state_index, next_virtual_state)
        self.solve_times.record(
            time, solution.solve_time_s, solution.osqp_solve_time_s
        )
        return applied, np.array(
            [
                float(solution.success),
                float(solution.iterations),
                failures,
                backups + float(solution.backup),
            ]
        )
