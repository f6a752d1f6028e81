"""When a run stops as diverged: a non-finite or far-out-of-limits arm
state (``DivergenceGuard``), a non-finite logged signal, or an integrator
failure.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_smpc.arm.plant import JointLimits, driven_joint_labels
from drake_smpc.closed_loop.diagram import ClosedLoop
from drake_smpc.config.scenario import (
    DivergenceBounds,
    JointConstraints,
    Scenario,
)

# How often a run checks for divergence (and reports progress): the MPC's
# period, so a diverged run stops within one update of leaving the bounds.
DIVERGENCE_CHECK_PERIOD_S = 0.01


class DivergenceGuard:
    """Says why a run must stop: a non-finite arm state, or one far outside
    its limits (|q_i| beyond the URDF limit + the scenario's
    ``divergence.position_margin_rad`` or |q̇_i| beyond
    ``divergence.velocity_factor`` × its constraint). ``constraints``:
    complete (``plant_constraints``); ``limits``: the model's."""

    def __init__(
        self,
        plant: MultibodyPlant,
        constraints: JointConstraints,
        limits: JointLimits,
        bounds: DivergenceBounds,
    ) -> None:
        self._plant = plant
        self._joint_names = driven_joint_labels(plant)
        ranges = constraints.position_ranges()
        velocity = constraints.velocity_limits()
        far = limits.position.widened(bounds.position_margin_rad)
        self._position_bound = far
        self._velocity_bound = bounds.velocity_factor * velocity
        self._state_lower = np.concatenate([far.lower, -self._velocity_bound])
        self._state_upper = np.concatenate([far.upper, self._velocity_bound])
        self._constraint_lower = np.concatenate([ranges.lower, -velocity])
        self._constraint_upper = np.concatenate([ranges.upper, velocity])
        self._worst_excess = np.zeros(2)

    @staticmethod
    def of(closed_loop: ClosedLoop, scenario: Scenario) -> DivergenceGuard:
        """The guard of ``closed_loop`` with ``scenario``'s bounds."""
        return DivergenceGuard(
            closed_loop.plant,
            closed_loop.constraints,
            closed_loop.limits,
            scenario.divergence,
        )

    def record(self, root_context) -> None:
        """Keeps the largest excess of |q| and |q̇| over the constraints at
        this step (called after every integrator step: the full-rate limit
        check the summaries report, ``worst_violations``)."""
        state = self._plant.GetPositionsAndVelocities(
            self._plant.GetMyContextFromRoot(root_context)
        )
        excess = np.maximum(
            state - self._constraint_upper, self._constraint_lower - state
        )
        if excess.max() <= 0.0 or not np.isfinite(state).all():
            return  # within the limits, or past recording (the guard stops it)
        n = self._plant.num_positions()
        self._worst_excess = np.maximum(
            self._worst_excess, [excess[:n].max(), excess[n:].max()]
        )

    def worst_violations(self) -> tuple[float, float]:
        """(rad, rad/s): the largest excess over the position and velocity
        constraints at any integrator step so far (0 when they held)."""
        return float(self._worst_excess[0]), float(self._worst_excess[1])

    def check(self, root_context) -> str | None:
        plant = self._plant
        state = plant.GetPositionsAndVelocities(
            plant.GetMyContextFromRoot(root_context)
        )
        # Every step: one comparison (False for NaN too) in the usual case.
        if ((state >= self._state_lower) & (state <= self._state_upper)).all():
            return None
        n = plant.num_positions()
        time = root_context.get_time()
        if not np.isfinite(state).all():
            return f"non-finite arm state at t = {time:.3f} s"
        velocity_bound = self._velocity_bound
        for quantity, values, excess, unit, noun in (
            ("position", state[:n], self._position_bound.excess(state[:n]),
             "rad", "limits"),
            ("velocity", state[n:], np.abs(state[n:]) - velocity_bound,
             "rad/s", "limit"),
        ):  # fmt: skip
            if np.any(excess > 0):
                joint = int(np.argmax(excess))
                return (
                    f"{self._joint_names[joint]} {quantity} "
                    f"{values[joint]:.3g} {unit} is far outside its {noun} "
                    f"at t = {time:.3f} s"
                )
        return None


def non_finite_signal(logs: dict[str, np.ndarray]) -> str | None:
    for name in ("q", "v", "actuation"):
        bad = ~np.isfinite(logs[name]).all(axis=0)
        if bad.any():
            time = logs["time"][int(np.argmax(bad))]
            return f"non-finite {name} at t = {time:.3f} s"
    return None


def finite_prefix(logs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The samples before the first non-finite one (metrics stay finite)."""
    finite = np.ones(len(logs["time"]), dtype=bool)
    for values in logs.values():
        finite &= np.isfinite(values).reshape(-1, len(logs["time"])).all(axis=0)
    count = int(np.argmin(finite)) if not finite.all() else len(finite)
    return {name: values[..., :count] for name, values in logs.items()}


# How Drake's integrators (IntegratorBase) and a discrete plant's solver
# (SAP, plant.time_step_s > 0) say they gave up: the only RuntimeErrors of
# a run that are results rather than bugs.
INTEGRATOR_FAILURE_MESSAGES = (
    "smaller than minimum",
    "step size",
    "Integrator",
    "integrator",
    "solver failed to converge",
)


def is_integrator_failure(error: RuntimeError) -> bool:
    text = str(error)
    return type(error) is RuntimeError and any(
        message in text for message in INTEGRATOR_FAILURE_MESSAGES
    )
