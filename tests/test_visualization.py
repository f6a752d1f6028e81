"""The 3-D replay: a standalone HTML file that draws the arm."""

import base64
import re
import shutil
import struct
import subprocess
import tempfile

import matplotlib.image
import msgpack
import numpy as np
import pytest
from pydrake.geometry import Meshcat

from drake_smpc.cli import main
from drake_smpc.closed_loop.meshcat import GHOST_OPACITY
from drake_smpc.closed_loop.simulation import simulate
from drake_smpc.config.loading import load_scenario

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    """A 0.3 s run recorded as a standalone HTML replay."""
    folder = tmp_path_factory.mktemp("replay")
    html = folder / "replay.html"
    arguments = ["simulate", "--duration", "0.3", "--quiet"]
    arguments += ["--meshcat-html", str(html), "--out", str(folder)]
    assert main(arguments) == 0
    return html


def test_meshcat_html_is_written(replay):
    text = replay.read_text()
    assert text.startswith("<!DOCTYPE html>")
    assert len(text) > 1_000_000  # the viewer is inlined: plays offline
    # The camera looks at the arm (Meshcat's frame is y-up: x, z, -y).
    commands = _replay_commands(text)
    assert {"type": "set_target", "value": [0.3, 0.45, 0.0]} in commands
    assert any(
        c.get("path") == "/Cameras/default/rotated/<object>"
        and c.get("property") == "position"
        and c.get("value") == [1.2, 1.0, 1.5]
        for c in commands
    )


def _replay_commands(html: str) -> list[dict]:
    """Meshcat's commands the replay embeds (msgpack, base64)."""
    commands = []
    for match in re.finditer(r"base64,([A-Za-z0-9+/=]+)", html):
        try:
            command = msgpack.unpackb(
                base64.b64decode(match.group(1)), strict_map_key=False
            )
        except (ValueError, msgpack.ExtraData, msgpack.FormatError):
            continue
        if isinstance(command, dict):
            commands.append(command)
    return commands


def _replay_opacities(html: str) -> dict[str, set[float]]:
    """The modulated_opacity each arm's geometry gets in the replay (the
    HTML embeds Meshcat's msgpack commands as base64)."""
    opacities: dict[str, set[float]] = {}
    for match in re.finditer(r"base64,([A-Za-z0-9+/=]+)", html):
        raw = base64.b64decode(match.group(1))
        if b"modulated_opacity" not in raw:
            continue
        path = re.findall(rb"/drake/[a-z_]+", raw)[0].decode()
        value = raw[raw.find(b"value") + 5 :]
        number = (
            struct.unpack(">d", value[1:9])[0] if value[0] == 0xCB else value[0]
        )
        opacities.setdefault(path, set()).add(number)
    return opacities


def test_the_replay_draws_the_nominal_arm_translucent(replay):
    opacities = _replay_opacities(replay.read_text())
    assert opacities["/drake/arm"] == {1.0}
    assert opacities["/drake/nominal_arm"] == {GHOST_OPACITY}


def test_the_nominal_arm_is_drawn_as_a_ghost():
    meshcat = Meshcat()
    simulate(load_scenario("nominal"), duration_s=0.1, meshcat=meshcat)
    assert meshcat.HasPath("/drake/arm")
    assert meshcat.HasPath("/drake/nominal_arm")
    # Baselines without a nominal model have no ghost.
    baseline = Meshcat()
    simulate(
        load_scenario("nominal"),
        duration_s=0.1,
        meshcat=baseline,
        controller="pd",
    )
    assert baseline.HasPath("/drake/arm")
    assert not baseline.HasPath("/drake/nominal_arm")


@pytest.mark.skipif(
    CHROMIUM is None,
    reason="Debian's chromium is not installed (.ci/run installs it)",
)
def test_headless_chromium_draws_the_arm(tmp_path, replay):
    html = replay
    screenshot = tmp_path / "replay.png"
    subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={tempfile.mkdtemp()}",
            "--window-size=900,700",
            # A real-time wait: with --virtual-time-budget this Chromium
            # (156, software WebGL) never wrote the screenshot in 2 of 5
            # runs and hung until killed.
            "--timeout=6000",
            f"--screenshot={screenshot}",
            html.as_uri(),
        ],
        check=True,
        capture_output=True,
        stdin=subprocess.DEVNULL,
        timeout=120,
    )
    image = matplotlib.image.imread(screenshot)[..., :3]
    red, blue = image[..., 0], image[..., 2]
    # The arm's blue links (rgba 0.25 0.45 0.75) stand out from the grey
    # scene: a blank or failed page has none of these pixels.
    arm_blue = (blue > 0.55) & (red < 0.4) & (blue - red > 0.3)
    assert arm_blue.sum() > 500, f"only {arm_blue.sum()} arm pixels"
    assert np.std(image) > 0.05


def test_an_offline_replay_does_not_announce_a_server(capfd):
    """--meshcat-html writes a file: Drake's "Meshcat listening for
    connections at http://localhost:..." would send the user to a server
    that is gone when the run ends; --meshcat serves, and says where."""
    import argparse

    from drake_smpc.cli.arguments import start_meshcat

    start_meshcat(argparse.Namespace(meshcat=False, meshcat_html="r.html"))
    assert "listening" not in "".join(capfd.readouterr())
    start_meshcat(argparse.Namespace(meshcat=True, meshcat_html=None))
    assert "Meshcat is serving the arm at http" in capfd.readouterr().out
