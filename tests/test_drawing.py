"""Block diagrams: committed renderings are current and show the blocks."""

import shutil

import pytest

from drake_smpc.closed_loop.diagram import build_closed_loop
from drake_smpc.closed_loop.registry import controller_names
from drake_smpc.config.loading import load_controller_params, load_scenario
from drake_smpc.reporting.drawing import (
    DIAGRAMS_DIRECTORY,
    diagram_dot,
    render_svg,
    stable_dot,
)

PARAMS = load_controller_params()


def _closed_loop(controller, loggers=False):
    return build_closed_loop(
        load_scenario("nominal"), PARAMS, controller=controller, loggers=loggers
    )


@pytest.mark.parametrize("depth", [1, 2])
@pytest.mark.parametrize("controller", controller_names())
def test_committed_diagram_is_current(controller, depth):
    folder = DIAGRAMS_DIRECTORY if depth == 1 else DIAGRAMS_DIRECTORY / "inside"
    committed = folder / f"{controller}.dot"
    expected = diagram_dot(_closed_loop(controller), max_depth=depth)
    assert committed.read_text() == expected, (
        f"{committed} is stale: run `drake-smpc diagram --out diagrams` "
        "and `drake-smpc diagram --depth 2 --out diagrams/inside`"
    )
    assert (folder / f"{controller}.svg").stat().st_size > 5000


def test_dot_text_does_not_depend_on_what_was_built_before():
    first = diagram_dot(_closed_loop("sm-atmpc"))
    for _ in range(3):
        _closed_loop("pd")  # advances Drake's system id counter
    assert diagram_dot(_closed_loop("sm-atmpc")) == first


def test_sm_atmpc_diagram_shows_the_papers_blocks_and_wiring():
    closed_loop = _closed_loop("sm-atmpc")
    outline = diagram_dot(closed_loop).replace("\n", "<")
    inside = diagram_dot(closed_loop, max_depth=2).replace("\n", "<")
    top_level = (
        "plant",
        "sm_atmpc",
        "desired_trajectory",
        "actuation_sum",
        "firmware_gravity_compensation",
    )
    blocks = ("hofa_nominal_model", "sliding_mode_mpc", "auxiliary_controller")
    for name in top_level:
        assert f"name={name}<" in outline
    for name in blocks:
        assert f"name={name}<" not in outline
        assert f"name={name}<" in inside
    assert "_logger" not in outline
    assert "rankdir=LR" in outline
    assert "(split; 20 unconnected ports not drawn)" in outline
    assert "WorldModelInstance_state" not in outline
    assert ">state</TD>" in outline  # the connected plant ports stay
    expected = [
        (
            "desired_trajectory",
            "reference_trajectory",
            "sm_atmpc",
            "reference_trajectory",
        ),
        ("plant", "state", "sm_atmpc", "estimated_state"),
        ("sm_atmpc", "actuation", "actuation_sum", "u0"),
        ("actuation_sum", "sum", "plant", "actuation"),
    ]
    wired = _wiring(closed_loop.diagram)
    for connection in expected:
        assert connection in wired, connection
    expected_inside = [
        # The HOFA model is Drake's LinearSystem: ports u0 (τ̄), y0 (x̄).
        ("hofa_nominal_model", "y0", "sliding_mode_mpc", "nominal_state"),
        ("sliding_mode_mpc", "nominal_input", "hofa_nominal_model", "u0"),
        (
            "sliding_mode_mpc",
            "nominal_input",
            "auxiliary_controller",
            "nominal_input",
        ),
        ("hofa_nominal_model", "y0", "auxiliary_controller", "nominal_state"),
    ]
    wired_inside = _wiring(closed_loop.controller_system)
    for connection in expected_inside:
        assert connection in wired_inside, connection


def test_loggers_are_drawn_only_when_asked():
    dot = diagram_dot(_closed_loop("sm-atmpc", loggers=True))
    for name in ("state_logger", "actuation_logger", "deviation_logger"):
        assert f"name={name}\n" in dot


def test_nested_edges_stay_in_their_subgraph():
    """Sorting edges across subgraphs would move nodes into clusters."""
    text = (
        "digraph _70 {\nsubgraph cluster5diagram {\ns7:y0 -> s6:u0\n}\n"
        "s70:y0 -> s7:u0\n}"
    )
    lines = stable_dot(text).split("\n")
    assert lines[2] == "s2:y0 -> s3:u0"
    assert lines[4] == "s0:y0 -> s2:u0"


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
    assert text.lstrip().startswith("<?xml") and "name=pd" in text
