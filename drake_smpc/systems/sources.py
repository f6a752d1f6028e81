"""Sources of the reference: q_d(t) as a Drake Trajectory, on the ports the
controllers read.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    TrajectorySource,
)
from pydrake.trajectories import Trajectory

from drake_smpc.systems.leaf_systems import LeafSystemWithoutContinuousState


class TrajectoryValueSource(LeafSystemWithoutContinuousState):
    """Outputs one ``Trajectory`` object, computed once per Context.

    Drake's ``ConstantValueSource`` recomputes its output whenever time
    changes (its output depends on all sources), and for a Python object
    that is a deep copy: a new trajectory at every MPC update. Here the
    output depends on nothing, so the MPC reads the same object for the
    whole run (and its preview table stays valid).

    Outputs:
        reference_trajectory: the trajectory (abstract).
    """

    def __init__(self, trajectory: Trajectory) -> None:
        super().__init__()
        self._trajectory = trajectory
        self.DeclareAbstractOutputPort(
            "reference_trajectory",
            lambda: AbstractValue.Make(trajectory),
            self._calc_trajectory,
            prerequisites_of_calc={self.nothing_ticket()},
        )

    def _calc_trajectory(self, context: Context, value: AbstractValue) -> None:
        value.set_value(self._trajectory)


class DesiredTrajectory(Diagram):
    """The reference q_d(t), in every form a controller may read.

    Outputs:
        desired_state: [q_d; q̇_d], size 2n [rad, rad/s].
        desired_acceleration: q̈_d, size n [rad/s²].
        reference_trajectory: the ``Trajectory`` itself (abstract), for the
            MPC's preview.
    """

    def __init__(self, reference: Trajectory) -> None:
        super().__init__()
        builder = DiagramBuilder()
        state = builder.AddNamedSystem(
            "desired_state",
            TrajectorySource(reference, output_derivative_order=1),
        )
        acceleration = builder.AddNamedSystem(
            "desired_acceleration",
            TrajectorySource(reference.MakeDerivative(2)),
        )
        trajectory = builder.AddNamedSystem(
            "reference_trajectory", TrajectoryValueSource(reference)
        )
        for source in (state, acceleration, trajectory):
            builder.ExportOutput(source.get_output_port(), source.get_name())
        builder.BuildInto(self)
