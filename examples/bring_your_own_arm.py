# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Bring your own arm: SM-ATMPC on a Drake MultibodyPlant
#
# This notebook drives an arm that is not ours with the paper's
# sliding-mode adaptive tube MPC, in a diagram built by hand, the way a
# Drake user builds one. The arm, `six_joint_description/`, is written the
# way third-party robot descriptions are: a `world` joint, massless frames
# (`base_link`, `flange`, `tool0`), `package://` mesh paths with STL
# collision meshes, and no `<transmission>` elements. Its kinematics and
# masses are close to a UR5's.
#
# `jupytext --to ipynb examples/bring_your_own_arm.py` makes it a notebook;
# the test suite executes it (`tests/test_notebook.py`), and so does the
# documentation site's build. It runs from any folder of the repository: it
# finds `examples/six_joint_description/` from where it runs.

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import SVG, display
from pydot import graph_from_dot_data
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_smpc import (
    ArmDescription,
    load_controller_params,
    make_arm_plant,
    make_controller,
    populate_arm,
)
from drake_smpc.closed_loop.constructors import ANY_ARM_PARAMS
from drake_smpc.closed_loop.logs import (
    add_loggers,
    logs_from_loggers,
    metrics_from_loggers,
)
from drake_smpc.config import JointConstraints, Sinusoid
from drake_smpc.reporting.drawing import diagram_dot
from drake_smpc.systems.reference import make_reference
from drake_smpc.systems.sources import DesiredTrajectory


def example_folder(name: str) -> Path:
    """``examples/<name>`` of this repository, looked for from the
    working folder up (a notebook has no ``__file__``)."""
    for folder in (Path.cwd(), *Path.cwd().parents):
        for candidate in (folder / name, folder / "examples" / name):
            if (candidate / "package.xml").is_file():
                return candidate.resolve()
    raise FileNotFoundError(
        f"examples/{name} not found from {Path.cwd()}: run this notebook "
        "inside the drake_smpc repository"
    )


PACKAGE = example_folder("six_joint_description")

# %% [markdown]
# ## 1. The arm description
#
# The model file is given by its `package://` URL and the package by its
# `package.xml`. We drive the three pitch joints; the pan joint and the two
# wrist rolls are welded at the positions given (a locked joint costs
# nothing). The collision meshes are STL files, which Drake cannot make
# convex: they are dropped with one warning (the simulation has no contact).

# %%
arm = ArmDescription(
    model_file="package://six_joint_description/urdf/six_joint_arm.urdf",
    package_xml=[str(PACKAGE / "package.xml")],
    driven_joints=["shoulder_lift_joint", "elbow_joint", "wrist_1_joint"],
    locked_positions={"shoulder_pan_joint": 0.0, "wrist_2_joint": 0.5},
    tool_frame="tool0",
)

# %% [markdown]
# ## 2. The plant and the controller, by hand
#
# The simulated arm goes into the builder with its SceneGraph. The
# controller gets its *own* model of the arm (`make_arm_plant`: a separate,
# finalized plant) and is built like Drake's
# `InverseDynamicsController(robot, ...)`. Here that model is wrong the way
# real ones are: its link masses are 20 % low. The parameter table
# `params/any-arm.yaml` (`make_controller`'s default) serves any arm: its
# gains are rates in 1/s and its inertia estimate is the model's mass
# matrix at the nominal configuration, M̂(q̄).

# %%
reference = make_reference(
    Sinusoid(
        offset=[-0.5, 0.8, 0.3],
        amplitude=[0.3, 0.4, 0.4],
        frequency_hz=0.2,
        phase=[0.0, 0.785, 1.571],
    )
)
start = reference.value(0.0)[:, 0]
ANY_ARM_TABLE = load_controller_params(ANY_ARM_PARAMS)
constraints = JointConstraints(
    position_rad=[2.5, 2.5, 2.5], velocity_rad_s=[1.5, 1.5, 1.5]
)


def build(controller_name: str):
    """The closed loop with one controller, ready for a Simulator."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    populate_arm(plant, arm)
    controller = builder.AddSystem(
        make_controller(
            make_arm_plant(arm, mass_scale=0.8),
            controller_name,
            ANY_ARM_TABLE,
            constraints,
            initial_positions=start,
        )
    )
    desired = builder.AddNamedSystem(
        "desired_trajectory", DesiredTrajectory(reference)
    )
    for name in (
        "reference_trajectory",
        "desired_state",
        "desired_acceleration",
    ):
        if controller.HasInputPort(name):
            builder.Connect(
                desired.GetOutputPort(name), controller.GetInputPort(name)
            )
    builder.Connect(
        plant.get_state_output_port(),
        controller.GetInputPort("estimated_state"),
    )
    builder.Connect(
        controller.GetOutputPort("actuation"), plant.get_actuation_input_port()
    )
    # Logged by port name, as `simulate` logs (closed_loop/logs.py).
    signals = {
        "state": plant.get_state_output_port(),
        "desired_state": desired.GetOutputPort("desired_state"),
        "actuation": controller.GetOutputPort("actuation"),
    }
    for name in ("deviation", "tube_radius", "tube_clipped"):
        if controller.HasOutputPort(name):
            signals[name] = controller.GetOutputPort(name)
    loggers = add_loggers(builder, signals, period_s=0.01)
    # The arm starts 0.1 rad away from the reference, at rest.
    plant.SetDefaultPositions(start + np.array([0.1, -0.1, 0.1]))
    diagram = builder.Build()
    diagram.set_name("closed_loop")
    return diagram, loggers


diagram, loggers = build("sm-atmpc")

# %% [markdown]
# ## 3. The diagram
#
# Every block has the paper's name. At depth 1 (below) the controller
# `sm_atmpc` is one block; `diagram_dot(diagram, max_depth=2)` opens it:
# the sliding-mode MPC, the HOFA nominal model and the auxiliary controller.

# %%
display(
    SVG(graph_from_dot_data(diagram_dot(diagram, max_depth=1))[0].create_svg())
)

# %% [markdown]
# ## 4. Simulate with a plain `Simulator`
#
# No extra call: the controller starts from the measured state by its own
# initialization events (x̄(0) = x(0), v̂(0) = q̇(0), M̂(q(0))). The logs
# and `simulate`'s metrics come from the loggers (`logs_from_loggers`,
# `metrics_from_loggers`): keys `q`, `v`, `q_d`, `v_d`, `actuation`,
# `deviation`, `tube_radius`.


# %%
def run(diagram, loggers, duration_s=4.0):
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration_s)
    context = simulator.get_context()
    logs = logs_from_loggers(loggers, context, num_joints=3)
    metrics = metrics_from_loggers(loggers, context, constraints, duration_s)
    return logs, metrics


logs, metrics = run(diagram, loggers)
time, error = logs["time"], logs["q"] - logs["q_d"]
rmse = np.array(metrics["rmse_steady_rad"])
print("steady RMSE per joint [rad]:", np.array2string(rmse, precision=6))
print("settling time per joint [s]:", metrics["settling_time_s"])
assert np.all(rmse < 1e-3)

# %% [markdown]
# ## 5. Tracking and the tube
#
# The error |q − q_d| per joint, and the deviation from the nominal model
# |x_e| against the tube radius γ(t) the auxiliary controller keeps it in.

# %%
labels = arm.driven_joints
figure, axes = plt.subplots(1, 2, figsize=(11, 3.5))
for joint, label in enumerate(labels):
    axes[0].semilogy(time, np.abs(error[joint]) + 1e-9, label=label)
    axes[1].semilogy(time, np.abs(logs["deviation"][joint]) + 1e-9, label=label)
axes[1].semilogy(time, logs["tube_radius"], "k--", label="γ(t)")
axes[0].set(xlabel="time [s]", ylabel="|q − q_d| [rad]", title="tracking")
axes[1].set(xlabel="time [s]", ylabel="|x_e| [rad]", title="tube")
for axis in axes:
    axis.legend(fontsize=8)
    axis.grid(alpha=0.3)
plt.show()

# %% [markdown]
# ## 6. Swap in a baseline
#
# Every built-in controller has the same port contract: Drake's own
# computed-torque controller (`InverseDynamicsController` on the same
# wrong-mass model) drops into the same diagram.

# %%
baseline, baseline_loggers = build("computed-torque")
logs_b, metrics_b = run(baseline, baseline_loggers)
time_b, error_b = logs_b["time"], logs_b["q"] - logs_b["q_d"]
rmse_b = np.array(metrics_b["rmse_steady_rad"])
print(
    "computed torque, steady RMSE [rad]:", np.array2string(rmse_b, precision=6)
)

figure, axes = plt.subplots(1, 3, figsize=(12, 3), sharey=True)
for joint, label in enumerate(labels):
    axes[joint].semilogy(time, np.abs(error[joint]) + 1e-9, label="SM-ATMPC")
    axes[joint].semilogy(
        time_b, np.abs(error_b[joint]) + 1e-9, label="computed torque"
    )
    axes[joint].set(title=label, xlabel="time [s]")
    axes[joint].grid(alpha=0.3)
axes[0].set_ylabel("|q − q_d| [rad]")
axes[0].legend(fontsize=8)
plt.show()
