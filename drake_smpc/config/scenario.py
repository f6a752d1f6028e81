"""A scenario: one closed-loop experiment (reference, arm options,
disturbance, noise, simulator settings and the controller it runs).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from drake_smpc.config.arm import ArmDescription
from drake_smpc.config.joint_ranges import PositionEntry, PositionRanges
from drake_smpc.config.params import ControllerParams
from drake_smpc.config.requirements import (
    require,
    require_length,
    require_non_negative,
    require_positive,
)
from drake_smpc.config.simulator import derived_simulator_config

ARM_MODELS = ("xmate7pro_like_3dof", "xmate7pro_like")


@dataclass
class Sinusoid:
    """q_d,i(t) = offset_i + amplitude_i sin(2π frequency_hz t + phase_i)
    (units rad, rad, Hz, rad). YAML: ``reference: !Sinusoid {...}``, or an
    untagged mapping (the default reference)."""

    offset: list[float] = field(default_factory=lambda: [0.5, 0.3, -0.2])
    amplitude: list[float] = field(default_factory=lambda: [0.4, 0.5, 0.4])
    frequency_hz: float = 0.2
    phase: list[float] = field(default_factory=lambda: [0.0, 0.785, 1.571])

    def validate(self, num_joints: int) -> None:
        for name in ("offset", "amplitude", "phase"):
            require_length(getattr(self, name), num_joints, f"reference.{name}")
        require_positive(self.frequency_hz, "reference.frequency_hz")

    def start(self) -> np.ndarray:
        """q_d(0) [rad]."""
        return np.asarray(self.offset) + np.asarray(self.amplitude) * np.sin(
            self.phase
        )


@dataclass
class QuinticWaypoints:
    """q_d moves from one waypoint (a joint vector, rad) to the next by
    rest-to-rest quintic segments of ``segment_duration_s`` each, and holds
    the last one: a reference that changes (the paper's Fig. 6). YAML:
    ``reference: !QuinticWaypoints {waypoints: [...], ...}``."""

    waypoints: list[list[float]] = field(default_factory=list)
    segment_duration_s: float = 2.0

    def validate(self, num_joints: int) -> None:
        require(
            len(self.waypoints) >= 1,
            "reference.waypoints needs at least one waypoint",
        )
        for index, waypoint in enumerate(self.waypoints):
            require_length(
                waypoint, num_joints, f"reference.waypoints[{index}]"
            )
        require_positive(
            self.segment_duration_s, "reference.segment_duration_s"
        )


# The desired joint trajectory q_d(t): a tagged union, as
# manipulation/station.py's model drivers.
ReferenceConfig = Sinusoid | QuinticWaypoints


@dataclass
class JointConstraints:
    """The driven joints' constraints (eq 5): q_i in a position range
    [lower_i, upper_i], |q̇_i| ≤ velocity_rad_s_i.

    Args:
        position_rad: one entry per joint, a symmetric limit (``1.5``: the
            paper's |q_i| ≤ 1.5) or a pair ``[lower, upper]`` (a one-sided
            range, ``[-3.07, -0.07]``; ``.inf`` for a side without bound).
            Empty: the model's own ranges (a continuous joint: none).
        velocity_rad_s: one per joint; empty: the model's limits.
    """

    position_rad: list[PositionEntry] = field(default_factory=list)
    velocity_rad_s: list[float] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """Both lists given (nothing left to take from the model)."""
        return bool(self.position_rad) and bool(self.velocity_rad_s)

    def position_ranges(self) -> PositionRanges:
        return PositionRanges.from_entries(
            self.position_rad, "constraints.position_rad"
        )

    def velocity_limits(self) -> np.ndarray:
        return np.asarray(self.velocity_rad_s, dtype=float)

    def validate(self, num_joints: int) -> None:
        if self.position_rad:
            require_length(
                self.position_rad, num_joints, "constraints.position_rad"
            )
            self.position_ranges()
        if self.velocity_rad_s:
            require_length(
                self.velocity_rad_s, num_joints, "constraints.velocity_rad_s"
            )
            require_positive(self.velocity_rad_s, "constraints.velocity_rad_s")


@dataclass
class PlantOptions:
    """The simulated ("true") arm.

    Args:
        model: URDF stem in ``models/`` (``xmate7pro_like_3dof`` drives
            joints 2, 4, 6; ``xmate7pro_like`` all seven), or the path of
            a user's ``.urdf`` (a relative path is taken from the
            scenario file's folder) whose root link is welded to the world
            and whose ``flange`` link, if any, carries the payload.
        payload_kg: unmodelled payload [kg], a solid sphere at the tool
            frame (``flange``, or the arm description's ``tool_frame``).
        gravity_compensation: fraction of the arm's own gravity torque that
            the robot's firmware feeds forward (docs/method.md §8); 0 turns it
            off.
        mass_scale: every link mass of the true arm is multiplied by this
            (the firmware's gravity model keeps the nominal masses).
        damping_scale: every joint's damping (the unmodelled friction) is
            multiplied by this.
        arm: a user's arm description (``ArmDescription``: any model file
            Drake reads, package paths, driven and locked joints, frames,
            limits), in place of ``model``.
        time_step_s: 0: the arm is a continuous MultibodyPlant, integrated
            by the simulator; > 0: a discrete one stepping at this period
            (Drake's discrete solver), to measure a sampled loop the other
            way (docs/method.md §15). A discrete plant stops each joint at
            its model range (Drake's joint-limit constraints), so nothing
            can violate those ranges there.
    """

    model: str = "xmate7pro_like_3dof"
    payload_kg: float = 0.0
    gravity_compensation: float = 0.9
    mass_scale: float = 1.0
    damping_scale: float = 1.0
    arm: ArmDescription | None = None
    time_step_s: float = 0.0

    def validate(self) -> None:
        if self.arm is not None:
            self.arm.validate()
        require(
            math.isfinite(self.time_step_s) and self.time_step_s >= 0,
            "plant.time_step_s must be finite and ≥ 0",
        )
        require(
            self.model in ARM_MODELS or self.model.endswith(".urdf"),
            f"plant.model '{self.model}' is not one of: "
            f"{', '.join(ARM_MODELS)}, or a path to a .urdf file",
        )
        require(self.payload_kg >= 0, "plant.payload_kg must be ≥ 0")
        require(
            0.0 <= self.gravity_compensation <= 1.0,
            "plant.gravity_compensation must be in [0, 1]",
        )
        require_positive(self.mass_scale, "plant.mass_scale")
        require(self.damping_scale >= 0, "plant.damping_scale must be ≥ 0")


@dataclass
class Disturbance:
    """Uniform random joint torque in ±amplitude_nm, redrawn every period_s."""

    amplitude_nm: float = 0.0
    period_s: float = 0.001

    def validate(self) -> None:
        require(self.amplitude_nm >= 0, "disturbance.amplitude_nm must be ≥ 0")
        require_positive(self.period_s, "disturbance.period_s")


@dataclass
class ObservationNoise:
    """q_meas = q (1 + relative ξ), ξ ~ U(−1, 1) redrawn every period_s."""

    relative: float = 0.0
    period_s: float = 0.001

    def validate(self) -> None:
        require(self.relative >= 0, "observation_noise.relative must be ≥ 0")
        require_positive(self.period_s, "observation_noise.period_s")


@dataclass
class DivergenceBounds:
    """A run stops as diverged when the arm's state is non-finite, beyond
    the URDF position limits by ``position_margin_rad``, or faster than
    ``velocity_factor`` times its velocity constraint."""

    position_margin_rad: float = 1.0
    velocity_factor: float = 5.0

    def validate(self) -> None:
        require(
            self.position_margin_rad >= 0,
            "divergence.position_margin_rad must be ≥ 0",
        )
        require_positive(self.velocity_factor, "divergence.velocity_factor")


VELOCITY_SOURCES = ("differentiated", "measured")
MPC_SOLVE_TIMES = ("at_tick", "between_ticks")
# A status older than this many servo periods is stale: the served
# controller (``drake-smpc serve --stale-periods``) holds the arm and stops.
STALE_PERIODS = 10


@dataclass
class ServoConfig:
    """The controller as a robot runs it: a periodic program (docs/method.md
    §15). YAML: a scenario's ``servo:`` section; absent, the controller is
    the continuous-time design. The defaults are a torque-controlled arm's
    (Panda/FCI, iiwa/FRI): 1 kHz, one period of latency, 6e-6 rad encoder
    steps, the velocity differentiated and low-passed at 200 Hz.

    Args:
        period_s: the servo period T [s]: the controller samples its
            inputs, evaluates its law and holds its torque every T.
        latency_s: measurement-to-torque delay [s], a whole number of
            periods (0 allowed): the torque computed from the sample at
            t_k acts from t_k + latency_s to t_(k+1) + latency_s.
        position_resolution_rad: the encoders' quantisation step of q
            [rad] (0: none; 6e-6 ≈ 2π / 2^20).
        velocity: where q̇ comes from: ``differentiated`` (the quantised q
            differentiated over one period and low-passed, as the robot's
            firmware estimates it) or ``measured`` (the plant's q̇,
            sampled).
        velocity_filter_hz: the first-order low-pass of the differentiated
            velocity [Hz] (0: none); unused with ``velocity: measured``.
        mpc_solve: when a tube MPC solves its QP: ``at_tick`` (inside the
            servo tick of t_k, before its torque) or ``between_ticks``
            (half a period before t_k, from the nominal model's x̄(t_k),
            which is exact: the same τ̄ bit for bit, and the tick no longer
            waits for the solve; ``NominalMpc``'s ``solve_ahead_s``). The
            torques at the ticks are the same either way; what differs is
            when the work is done, which decides whether a real-time tick
            (``drake-smpc serve``) fits its period.
    """

    period_s: float = 0.001
    latency_s: float = 0.001
    position_resolution_rad: float = 6.0e-6
    velocity: str = "differentiated"
    velocity_filter_hz: float = 200.0
    mpc_solve: str = "at_tick"

    @property
    def latency_periods(self) -> int:
        """latency_s in periods (validated to be whole)."""
        return round(self.latency_s / self.period_s)

    def validate(self) -> None:
        require_positive(self.period_s, "servo.period_s")
        require_non_negative(self.latency_s, "servo.latency_s")
        periods = self.latency_s / self.period_s
        require(
            abs(periods - round(periods)) < 1e-9,
            f"servo.latency_s ({self.latency_s:g}) must be a whole number "
            f"of servo.period_s ({self.period_s:g})",
        )
        require_non_negative(
            self.position_resolution_rad, "servo.position_resolution_rad"
        )
        require(
            self.velocity in VELOCITY_SOURCES,
            f"servo.velocity '{self.velocity}' is not one of: "
            f"{', '.join(VELOCITY_SOURCES)}",
        )
        require_non_negative(
            self.velocity_filter_hz, "servo.velocity_filter_hz"
        )
        require(
            self.mpc_solve in MPC_SOLVE_TIMES,
            f"servo.mpc_solve '{self.mpc_solve}' is not one of: "
            f"{', '.join(MPC_SOLVE_TIMES)}",
        )
        if self.velocity_filter_hz > 0.0:
            require(
                self.velocity_filter_hz < 0.5 / self.period_s,
                f"servo.velocity_filter_hz ({self.velocity_filter_hz:g}) "
                "must be below the Nyquist frequency of servo.period_s "
                f"({0.5 / self.period_s:g} Hz)",
            )


@dataclass
class ControllerSelection:
    """``controller: {name: pd, params: {pd: {kp: [30, 12, 18]}}}``: the
    controller a scenario runs by default (``drake-smpc controllers``
    lists the names), and the parameter table its runs use. In a file,
    ``params`` states only what differs from the table the scenario names
    (``controller_params``), the way ``yaml_load_typed(defaults=...)``
    merges; in Python it is the whole table (``load_controller_params``).
    """

    name: str = "sm-atmpc"
    params: ControllerParams = field(default_factory=ControllerParams)


@dataclass
class Scenario:
    """One closed-loop experiment: the reference, the arm and its troubles.

    ``initial_offset`` is q(0) − q_d(0) in rad; q̇(0) = 0.
    ``controller_params`` names the parameter table (a file in
    ``drake_smpc/params``); empty means the paper's 3-joint table
    ``controllers.yaml``. ``simulator_config`` is Drake's
    ``SimulatorConfig`` (integration scheme, accuracy, maximum step); when
    it is None the run derives one from the scenario
    (``chosen_simulator_config``);
    ``log_period_s`` the sampling period of every logger; ``divergence``
    when a run stops as diverged. ``servo`` runs the controller as a
    periodic program with latency and real sensors (``ServoConfig``;
    None: the continuous-time design). ``controller`` (a
    ``ControllerSelection``) selects the controller the commands run by
    default and holds the table its runs use; a loaded file always has one
    (SM-ATMPC on the named table if the file has no ``controller:``), a
    Scenario built in Python may leave it None (SM-ATMPC on the named
    table). A file without ``name:`` is named after its stem.
    """

    name: str = "nominal"
    description: str = ""
    duration_s: float = 10.0
    seed: int = 0
    reference: ReferenceConfig = field(default_factory=Sinusoid)
    initial_offset: list[float] = field(
        default_factory=lambda: [0.15, -0.15, 0.15]
    )
    constraints: JointConstraints = field(default_factory=JointConstraints)
    plant: PlantOptions = field(default_factory=PlantOptions)
    disturbance: Disturbance = field(default_factory=Disturbance)
    observation_noise: ObservationNoise = field(
        default_factory=ObservationNoise
    )
    controller_params: str = ""
    simulator_config: SimulatorConfig | None = None
    log_period_s: float = 0.01
    divergence: DivergenceBounds = field(
        default_factory=lambda: DivergenceBounds()
    )
    controller: ControllerSelection | None = None
    servo: ServoConfig | None = None

    def chosen_simulator_config(
        self, fastest_rate_per_s: float = 0.0
    ) -> SimulatorConfig:
        """``simulator_config``, or the one derived from the scenario's
        sample-and-hold signals and its controller's fastest mode
        (``ClosedLoop.fastest_rate_per_s``) when it is None."""
        if self.simulator_config is not None:
            return self.simulator_config
        return derived_simulator_config(self, fastest_rate_per_s)

    def validate(self, num_joints: int) -> None:
        """Sizes and signs for an arm of ``num_joints`` (the plant options
        are checked before the plant is built, ``PlantOptions.validate``;
        the controller's parameters by its entry's ``check``)."""
        require(
            0 <= self.seed < 2**32,
            f"seed must be a whole number in [0, 2**32), got {self.seed}",
        )
        self.reference.validate(num_joints)
        require_length(self.initial_offset, num_joints, "initial_offset")
        self.constraints.validate(num_joints)
        require_positive(self.duration_s, "duration_s")
        if self.simulator_config is not None:
            require_positive(
                self.simulator_config.max_step_size,
                "simulator_config.max_step_size",
            )
            require_positive(
                self.simulator_config.accuracy, "simulator_config.accuracy"
            )
        require_positive(self.log_period_s, "log_period_s")
        self.divergence.validate()
        self.disturbance.validate()
        self.observation_noise.validate()
        if self.servo is not None:
            self.servo.validate()
            step = self.plant.time_step_s
            steps = self.servo.period_s / step if step > 0.0 else 1.0
            require(
                abs(steps - round(steps)) < 1e-9,
                f"plant.time_step_s ({step:g}) must divide servo.period_s "
                f"({self.servo.period_s:g}): the plant steps between ticks",
            )
