"""The Rerun viewer shows a replay: a screenshot under Xvfb is not blank (DESIGN §9, §12).

Starts a private Xvfb display, opens a saved ``mrg-replay`` .rrd in a new viewer
(``--port auto``, so a viewer already running elsewhere is not reused), grabs the root window
with ``xwd``, converts it to PNG with ImageMagick and checks the picture has content. Skipped
when Xvfb, xwd, ImageMagick or the rerun CLI are missing. Bounded: the viewer gets at most
:data:`VIEWER_TIMEOUT_S` seconds to draw.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from mrg_pipeline.cli.replay import main
from mrg_pipeline.record.synthetic import write_synthetic_episode

VIEWER_TIMEOUT_S = 60.0
SCREEN = (1280, 800)

pytestmark = pytest.mark.display


def _tool(name: str) -> str | None:
    beside = Path(sys.executable).with_name(name)
    return str(beside) if beside.exists() else shutil.which(name)


def _free_display() -> int:
    for n in range(90, 200):
        if not Path(f"/tmp/.X{n}-lock").exists() and not Path(f"/tmp/.X11-unix/X{n}").exists():
            return n
    pytest.skip("no free X display number")


def _grab(display: int, folder: Path, convert: str) -> np.ndarray | None:
    """A screenshot of the display as an RGB array (None when it could not be taken)."""
    xwd_file, png = folder / "screen.xwd", folder / "screen.png"
    env = dict(os.environ, DISPLAY=f":{display}")
    with open(xwd_file, "wb") as out:
        if subprocess.run(["xwd", "-root", "-silent"], stdout=out, env=env, timeout=20).returncode != 0:
            return None
    if subprocess.run([convert, str(xwd_file), str(png)], timeout=30).returncode != 0:
        return None
    img = cv2.imread(str(png), cv2.IMREAD_COLOR)
    return None if img is None else img[:, :, ::-1]


def _content(img: np.ndarray) -> tuple[float, int]:
    """(standard deviation of the grey levels, number of distinct colours in a coarse palette)."""
    grey = img.mean(axis=2)
    coarse = (img // 32).reshape(-1, 3)
    return float(grey.std()), len(np.unique(coarse, axis=0))


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


@pytest.fixture
def screen(tmp_path: Path):
    """A private Xvfb display: yields (display number, ImageMagick convert, rerun CLI)."""
    rerun, convert = _tool("rerun"), shutil.which("convert") or shutil.which("magick")
    if not (shutil.which("Xvfb") and shutil.which("xwd") and convert and rerun):
        pytest.skip("needs Xvfb, xwd, ImageMagick and the rerun CLI")
    display = _free_display()
    xvfb = subprocess.Popen(["Xvfb", f":{display}", "-screen", "0", f"{SCREEN[0]}x{SCREEN[1]}x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10
        while not Path(f"/tmp/.X11-unix/X{display}").exists():
            if xvfb.poll() is not None or time.monotonic() > deadline:
                pytest.skip("Xvfb did not start")
            time.sleep(0.1)
        yield display, convert, rerun
    finally:
        _stop(xvfb)


def _viewer(rerun: str, display: int, folder: Path, args: list[str], **env_extra: str) -> subprocess.Popen[bytes]:
    """Start a Rerun viewer on ``display`` with ``args``; its output goes to ``viewer.log``."""
    env = dict(os.environ, DISPLAY=f":{display}", RUST_LOG="warn", **env_extra)
    env.pop("WAYLAND_DISPLAY", None)
    log = open(folder / "viewer.log", "wb")  # noqa: SIM115 - the viewer process owns it
    return subprocess.Popen([rerun, "--window-size", f"{SCREEN[0]}x{SCREEN[1]}", *args],
                            stdout=log, stderr=subprocess.STDOUT, env=env)


def test_viewer_screenshot_of_a_replay_is_not_blank(tmp_path: Path, screen) -> None:
    display, convert, rerun = screen
    mcap = write_synthetic_episode(tmp_path / "ep.mcap", steps=30, image_every=15).path
    rrd = tmp_path / "ep.rrd"
    assert main([str(mcap), "--save", str(rrd), "--quiet"]) == 0
    viewer = _viewer(rerun, display, tmp_path, ["--port", "auto", str(rrd)])
    try:
        best = (0.0, 0)
        deadline = time.monotonic() + VIEWER_TIMEOUT_S
        while time.monotonic() < deadline:
            time.sleep(3)
            if viewer.poll() is not None:
                pytest.fail(f"the viewer exited ({viewer.returncode}):\n{(tmp_path / 'viewer.log').read_text()[-2000:]}")
            img = _grab(display, tmp_path, convert)
            if img is None:
                continue
            best = max(best, _content(img))
            if best[0] > 20 and best[1] > 20:
                break
        assert best[0] > 20 and best[1] > 20, f"screenshot looks blank: grey std {best[0]:.1f}, {best[1]} colours"
    finally:
        _stop(viewer)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _region(img: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    h, w = img.shape[:2]
    return img[int(y0 * h):int(y1 * h), int(x0 * w):int(x1 * w)]


def test_spawn_shows_the_camera_view_over_a_stale_persisted_blueprint(tmp_path: Path, screen,
                                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """Regression (defect: "camera + MRG" said "No data available" with ``--spawn`` only).

    The viewer restores, per application id, the blueprint it last showed (persisted in its
    data folder) in preference to a *default* blueprint sent by the SDK; one saved by an older
    mrg-replay bound the camera views to a frame that no longer exists. The viewer here gets a
    private data folder holding such a stale blueprint; ``mrg-replay --spawn`` must still show
    the camera image (the top-right view has the colourful synthetic image, not a blank panel).
    """
    import socket

    from mrg_pipeline.replay import entities as E
    from mrg_pipeline.replay.blueprint import make_blueprint
    from mrg_pipeline.replay.load import open_episode

    display, convert, rerun = screen
    mcap = write_synthetic_episode(tmp_path / "ep.mcap", steps=30, image_every=15).path
    data = tmp_path / "share"
    (data / "rerun" / "blueprints").mkdir(parents=True)
    with monkeypatch.context() as m:  # the layout of an older version: another image-plane frame
        m.setattr(E, "IMAGE_PLANE_FRAME", "camera_image_plane")
        make_blueprint(open_episode(mcap)[1]).save(E.APPLICATION_ID, data / "rerun" / "blueprints" / "mrg-replay.rbl")
    port = _free_port()
    viewer = _viewer(rerun, display, tmp_path, ["--port", str(port)], XDG_DATA_HOME=str(data))
    try:
        deadline = time.monotonic() + VIEWER_TIMEOUT_S
        while True:  # wait for the viewer's gRPC port, so that --spawn connects to this viewer
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            if viewer.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"the viewer did not listen:\n{(tmp_path / 'viewer.log').read_text()[-2000:]}")
            time.sleep(0.3)
        assert main([str(mcap), "--spawn", "--port", str(port), "--quiet"]) == 0
        best = 0.0
        deadline = time.monotonic() + VIEWER_TIMEOUT_S
        while time.monotonic() < deadline:
            time.sleep(3)
            img = _grab(display, tmp_path, convert)
            if img is None:
                continue
            # the camera view: the left of the right column's upper part (below the tab bar; the
            # viewer's notices pop up further right, its "No data available" in the middle)
            best = max(best, _content(_region(img, 0.55, 0.10, 0.70, 0.44))[0])
            if best > 30:
                break
        assert best > 30, f"the camera view looks empty (grey std {best:.1f}): a stale blueprint won?"
    finally:
        _stop(viewer)
