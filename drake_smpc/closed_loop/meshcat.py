"""The Meshcat visualizers of a closed loop: the simulated arm and, for
controllers with a nominal model, the nominal arm x̄ as a translucent ghost
(a geometry-only copy of the arm posed by the HOFA model's state).
"""

from __future__ import annotations

from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
    SceneGraph,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import SharedPointerSystem
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from drake_smpc.arm.plant import populate_arm
from drake_smpc.config.scenario import PlantOptions

ACTUAL_PREFIX = "arm"
NOMINAL_PREFIX = "nominal_arm"
GHOST_OPACITY = 0.3
RECORDING_FRAMES_PER_SECOND = 32.0


def add_meshcat_visualizers(
    builder: DiagramBuilder,
    meshcat: Meshcat,
    model: str | PlantOptions,
    nominal_state: OutputPort | None,
) -> None:
    """Adds the actual arm's visualizer (and the nominal ghost's)."""
    scene_graph = builder.GetSubsystemByName("scene_graph")
    MeshcatVisualizer.AddToBuilder(
        builder,
        scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix=ACTUAL_PREFIX),
    ).set_name("meshcat_visualizer")
    if nominal_state is None:
        return
    ghost_scene_graph = builder.AddNamedSystem(
        "nominal_arm_scene_graph", SceneGraph()
    )
    ghost = MultibodyPlant(time_step=0.0)
    ghost.set_name("nominal_arm")
    ghost.RegisterAsSourceForSceneGraph(ghost_scene_graph)
    populate_arm(ghost, model)
    SharedPointerSystem.AddToBuilder(builder, ghost)
    to_pose = builder.AddNamedSystem(
        "nominal_arm_pose",
        MultibodyPositionToGeometryPose(ghost, input_multibody_state=True),
    )
    builder.Connect(nominal_state, to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(),
        ghost_scene_graph.get_source_pose_port(ghost.get_source_id()),
    )
    MeshcatVisualizer.AddToBuilder(
        builder,
        ghost_scene_graph,
        meshcat,
        MeshcatVisualizerParams(
            role=Role.kIllustration,
            prefix=NOMINAL_PREFIX,
            # Applied by the visualizer after it adds the geometry, so the
            # ghost is translucent in a recorded replay too (a property
            # set at build time is lost there).
            enable_alpha_slider=True,
            initial_alpha_slider_value=GHOST_OPACITY,
        ),
    ).set_name("nominal_meshcat_visualizer")
