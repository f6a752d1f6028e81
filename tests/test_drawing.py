"""Block diagrams: committed renderings are current and show the blocks."""

import shutil

import pytest

from drake_smpc.config import load_controller_params, load_scenario
from drake_smpc.controllers import controller_names
from drake_smpc.diagram import build_closed_loop
from drake_smpc.drawing import (
    DIAGRAMS_DIRECTORY,
    diagram_dot,
    render_svg,
    stable_dot,
)

PARAMS = load_controller_params()


def _closed_loop(controller):
    return build_closed_loop(
        load_scenario("nominal"), PARAMS, controller=controller
    )


@pytest.mark.parametrize("controller", controller_names(PARAMS))
def test_committed_diagram_is_current(controller):
    committed = DIAGRAMS_DIRECTORY / f"{controller}.dot"
    assert committed.read_text() == diagram_dot(_closed_loop(controller)), (
        f"diagrams/{controller}.dot is stale: run "
        "`drake-smpc diagram --out diagrams`"
    )
    assert (DIAGRAMS_DIRECTORY / f"{controller}.svg").stat().st_size > 5000


def test_dot_text_does_not_depend_on_what_was_built_before():
    first = diagram_dot(_closed_loop("sm-atmpc"))
    for _ in range(3):
        _closed_loop("pd")  # advances Drake's system id counter
    assert diagram_dot(_closed_loop("sm-atmpc")) == first


def test_sm_atmpc_diagram_shows_the_papers_blocks_and_wiring():
    closed_loop = _closed_loop("sm-atmpc")
    dot = diagram_dot(closed_loop)
    for name in (
        "plant",
        "hofa_nominal_model",
        "sliding_mode_mpc",
        "auxiliary_controller",
        "desired_trajectory",
        "state_logger",
        "torque_logger",
        "actuation_sum",
        "firmware_gravity_compensation",
    ):
        assert f"name={name}<" in dot.replace("\n", "<")
    assert "rankdir=LR" in dot
    assert "(split)" in dot  # the plant is drawn as input and output halves
    expected = [
        (
            "hofa_nominal_model",
            "nominal_state",
            "sliding_mode_mpc",
            "nominal_state",
        ),
        (
            "sliding_mode_mpc",
            "nominal_input",
            "hofa_nominal_model",
            "nominal_input",
        ),
        (
            "sliding_mode_mpc",
            "nominal_input",
            "auxiliary_controller",
            "nominal_input",
        ),
        (
            "hofa_nominal_model",
            "nominal_state",
            "auxiliary_controller",
            "nominal_state",
        ),
        ("plant", "state", "auxiliary_controller", "estimated_state"),
        ("auxiliary_controller", "actuation", "actuation_sum", "u0"),
        ("actuation_sum", "sum", "plant", "actuation"),
    ]
    wired = _wiring(closed_loop.diagram)
    for connection in expected:
        assert connection in wired, connection


def _wiring(diagram):
    """(source system, output port, sink system, input port) names."""
    wired = set()
    for (sink_system, sink_index), (
        source_system,
        source_index,
    ) in diagram.connection_map().items():
        wired.add(
            (
                source_system.get_name(),
                source_system.get_output_port(source_index).get_name(),
                sink_system.get_name(),
                sink_system.get_input_port(sink_index).get_name(),
            )
        )
    return wired


def test_stable_dot_renumbers_ids():
    text = "digraph _70 {\nsubgraph cluster70diagram {\ns52:y0 -> s3:u0\n"
    assert stable_dot(text) == (
        "digraph _0 {\nsubgraph cluster0diagram {\ns1:y0 -> s2:u0\n"
    )


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz missing")
def test_render_svg(tmp_path):
    path = tmp_path / "pd.svg"
    render_svg(diagram_dot(_closed_loop("pd")), path)
    text = path.read_text()
    assert text.lstrip().startswith("<?xml") and "pd_controller" in text
