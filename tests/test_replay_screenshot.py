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


def test_viewer_screenshot_of_a_replay_is_not_blank(tmp_path: Path) -> None:
    rerun, convert = _tool("rerun"), shutil.which("convert") or shutil.which("magick")
    if not (shutil.which("Xvfb") and shutil.which("xwd") and convert and rerun):
        pytest.skip("needs Xvfb, xwd, ImageMagick and the rerun CLI")
    mcap = write_synthetic_episode(tmp_path / "ep.mcap", steps=30, image_every=15).path
    rrd = tmp_path / "ep.rrd"
    assert main([str(mcap), "--save", str(rrd), "--quiet"]) == 0

    display = _free_display()
    xvfb = subprocess.Popen(["Xvfb", f":{display}", "-screen", "0", f"{SCREEN[0]}x{SCREEN[1]}x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    viewer = None
    try:
        deadline = time.monotonic() + 10
        while not Path(f"/tmp/.X11-unix/X{display}").exists():
            if xvfb.poll() is not None or time.monotonic() > deadline:
                pytest.skip("Xvfb did not start")
            time.sleep(0.1)
        env = dict(os.environ, DISPLAY=f":{display}", RUST_LOG="warn")
        env.pop("WAYLAND_DISPLAY", None)
        log = open(tmp_path / "viewer.log", "wb")
        viewer = subprocess.Popen([rerun, "--port", "auto", "--window-size", f"{SCREEN[0]}x{SCREEN[1]}", str(rrd)],
                                  stdout=log, stderr=subprocess.STDOUT, env=env)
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
        if viewer is not None:
            _stop(viewer)
        _stop(xvfb)
