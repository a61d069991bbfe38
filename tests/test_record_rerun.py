"""The real ``rerun`` CLI opens our episode files (DESIGN §9: no project code needed).

Checks ``rerun mcap check``, ``rerun mcap convert``, ``rerun rrd verify`` and, with
``rerun rrd print``, that the camera images, depth, pinhole, /tf and the robot from
/robot_description land on the expected entities and frames.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mrg_pipeline.record.synthetic import CAMERA_FRAME, write_synthetic_episode
from rerun_cli import entities, run_rerun


_run = run_rerun
_entities = entities


def _cells(rrd: Path, entity: str) -> str:
    """The transposed, verbose table of one entity's chunks."""
    return _run("rrd", "print", "-vvv", "--transposed", "true", "--entity", entity, str(rrd)).stdout


@pytest.fixture(scope="module")
def converted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("rerun")
    mcap = write_synthetic_episode(folder / "ep.mcap", steps=50, image_every=25).path
    rrd = folder / "ep.rrd"
    _run("mcap", "convert", str(mcap), "-o", str(rrd))
    return mcap, rrd


def test_mcap_check_passes(converted: tuple[Path, Path]) -> None:
    mcap, _ = converted
    for args in (("mcap", "check", str(mcap)), ("mcap", "check", "--full", str(mcap))):
        rows = [l.split() for l in _run(*args).stdout.splitlines() if l.strip().startswith(("ok", "warn", "error"))]
        assert len(rows) == 15 and all(row[0] == "ok" for row in rows), rows


def test_rrd_verify_passes(converted: tuple[Path, Path]) -> None:
    _run("rrd", "verify", str(converted[1]))


def test_native_decoding_of_every_visual_topic(converted: tuple[Path, Path]) -> None:
    entities = _entities(converted[1])
    assert {"EncodedImage:blob", "CoordinateFrame:frame"} <= entities["/camera/color"]
    # foxglove.RawImage 16UC1 becomes a plain Image in Rerun 0.41 (a ROS 2 sensor_msgs/Image
    # 16UC1 would become a DepthImage); accept either so a Rerun upgrade does not break this.
    assert entities["/camera/depth"] & {"Image:buffer", "DepthImage:buffer"}
    assert {"Pinhole:image_from_camera", "Pinhole:parent_frame", "Pinhole:child_frame"} <= entities["/camera/calibration"]
    assert {"Transform3D:child_frame", "Transform3D:parent_frame"} <= entities["/tf"]
    assert "TextDocument:text" in entities["/robot_description"]
    for link in ("base_link", "link1", "link2"):  # the URDF, loaded from /robot_description
        assert f"/two_link/visual_geometries/{link}/visual_0" in entities
    assert "mrg.Outcome:message" in entities["/outcome"]  # our own protobuf, by reflection
    assert {"episode", "result"} <= entities["/__mcap_metadata"]


def test_images_sit_on_the_pinhole_image_plane_of_the_tf_camera_frame(converted: tuple[Path, Path]) -> None:
    rrd = converted[1]
    plane = f"{CAMERA_FRAME}_image_plane"
    calibration = _cells(rrd, "/camera/calibration")
    assert re.search(rf"Pinhole:parent_frame\s*┆\s*\[{CAMERA_FRAME}\]", calibration)
    assert re.search(rf"Pinhole:child_frame\s*┆\s*\[{plane}\]", calibration)
    for topic in ("/camera/color", "/camera/depth"):
        assert re.search(rf"CoordinateFrame:frame\s*┆\s*\[{plane}\]", _cells(rrd, topic)), topic
    tf = _cells(rrd, "/tf")
    for child in (CAMERA_FRAME, "base_link", "link1", "link2"):
        assert f"[{child}]" in tf
    robot = _cells(rrd, "/two_link/visual_geometries/link2/visual_0")
    assert re.search(r"CoordinateFrame:frame\s*┆\s*\[link2\]", robot)


def test_recovers_a_cut_file_like_our_reader(tmp_path: Path) -> None:
    from mrg_pipeline.record.reader import EpisodeReader

    mcap = write_synthetic_episode(tmp_path / "long.mcap", steps=500, image_every=25).path
    data = mcap.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    ours = EpisodeReader(cut)
    assert ours.partial
    rows = [l.split() for l in _run("mcap", "check", "--recover", str(cut)).stdout.splitlines()
            if l.strip().startswith("ok")]
    assert {row[3] for row in rows} == set(ours.counts())
    rrd = tmp_path / "cut.rrd"
    _run("mcap", "convert", "--recover", str(cut), "-o", str(rrd))
    _run("rrd", "verify", str(rrd))
