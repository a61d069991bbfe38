"""Builders of the foxglove and ROS 2 messages, checked against hand-worked bytes and layouts."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record import foxglove as fx
from mrg_pipeline.types import CameraIntrinsics, Pose


def test_cdr_string_bytes_by_hand() -> None:
    # "hi": header, length 3 (2 chars + NUL), 'h' 'i' NUL, one byte of padding to 8.
    assert fx.ros2_string_cdr("hi") == bytes(
        [0x00, 0x01, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x68, 0x69, 0x00, 0x00]
    )
    # "abc": length 4, no padding needed.
    assert fx.ros2_string_cdr("abc") == b"\x00\x01\x00\x00\x04\x00\x00\x00abc\x00"
    # "": just the NUL, three bytes of padding.
    assert fx.ros2_string_cdr("") == b"\x00\x01\x00\x00\x01\x00\x00\x00\x00\x00\x00\x00"
    assert len(fx.ros2_string_cdr("x" * 300)) % 4 == 0


@pytest.mark.parametrize("text", ["", "hi", "<robot name='r'/>", "ünïcødé 🤖", "a" * 1001])
def test_cdr_string_round_trip(text: str) -> None:
    payload = fx.ros2_string_cdr(text)
    assert fx.ros2_string_from_cdr(payload) == text
    (length,) = np.frombuffer(payload[4:8], "<u4")
    assert length == len(text.encode()) + 1


def test_depth_millimetres() -> None:
    depth = np.array([[0.0, 0.5, 1.2346, np.nan], [np.inf, -1.0, 70.0, 65.535]], np.float32)
    msg = fx.depth_image(1_500_000_000, "camera", depth)
    assert (msg.width, msg.height, msg.step, msg.encoding) == (4, 2, 8, "16UC1")
    mm = np.frombuffer(msg.data, "<u2").reshape(2, 4)
    assert mm.tolist() == [[0, 500, 1235, 0], [0, 0, 0, 65535]]
    assert msg.data[2:4] == b"\xf4\x01"  # 500 little-endian
    assert (msg.timestamp.seconds, msg.timestamp.nanos) == (1, 500_000_000)
    assert msg.frame_id == "camera"
    back = fx.depth_from_raw(msg)
    assert back.dtype == np.float32 and back[0, 1] == pytest.approx(0.5)


def test_depth_rejects_wrong_shape() -> None:
    with pytest.raises(RecordingError):
        fx.depth_image(0, "camera", np.zeros((2, 2, 3), np.float32))


def test_calibration_layout() -> None:
    intr = CameraIntrinsics(width=640, height=480, fx=600.0, fy=610.0, cx=319.5, cy=239.5)
    msg = fx.camera_calibration(0, "camera", intr)
    assert (msg.width, msg.height, msg.distortion_model) == (640, 480, "plumb_bob")
    assert list(msg.D) == [0.0] * 5
    k = np.array(msg.K).reshape(3, 3)
    p = np.array(msg.P).reshape(3, 4)
    assert np.allclose(k, intr.K)
    assert np.allclose(p[:, :3], intr.K) and np.allclose(p[:, 3], 0.0)
    assert np.allclose(np.array(msg.R).reshape(3, 3), np.eye(3))
    point = np.array([0.1, -0.05, 0.8, 1.0])  # camera frame, z forward
    u, v, w = p @ point
    assert (u / w, v / w) == pytest.approx((600 * 0.1 / 0.8 + 319.5, 610 * -0.05 / 0.8 + 239.5))


def test_frame_transforms_quaternion_order_and_stamp() -> None:
    half = math.sqrt(0.5)
    msg = fx.frame_transforms(2_000_000_007, [("world", "base_link", Pose((1.0, 2.0, 3.0), (half, 0.0, 0.0, half)))])
    (tf,) = msg.transforms
    assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "base_link")
    assert (tf.translation.x, tf.translation.y, tf.translation.z) == (1.0, 2.0, 3.0)
    assert (tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w) == pytest.approx((0, 0, half, half))
    assert (tf.timestamp.seconds, tf.timestamp.nanos) == (2, 7)


def test_compressed_image_png_is_lossless_and_rgb() -> None:
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[..., 0] = 255  # pure red
    rgb[10, 20] = (1, 2, 3)
    msg = fx.compressed_image(0, "camera", rgb, "png")
    assert msg.format == "png" and msg.data[:4] == b"\x89PNG"
    bgr = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
    assert np.array_equal(bgr[..., ::-1], rgb)


def test_compressed_image_jpeg() -> None:
    yy, xx = np.mgrid[0:480, 0:640]
    rgb = np.stack([xx % 256, yy % 256, np.full_like(xx, 100)], -1).astype(np.uint8)
    msg = fx.compressed_image(5, "camera", rgb, "jpeg")
    assert msg.format == "jpeg" and msg.data[:2] == b"\xff\xd8"
    decoded = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
    assert np.abs(decoded.astype(int) - rgb).mean() < 3


def test_compressed_image_rejects_bad_input() -> None:
    with pytest.raises(RecordingError):
        fx.compressed_image(0, "camera", np.zeros((4, 4), np.uint8))
    with pytest.raises(RecordingError):
        fx.compressed_image(0, "camera", np.zeros((4, 4, 3), np.float32))
    with pytest.raises(RecordingError):
        fx.compressed_image(0, "camera", np.zeros((4, 4, 3), np.uint8), "gif")  # type: ignore[arg-type]
    with pytest.raises(RecordingError):
        fx.timestamp(-1)
