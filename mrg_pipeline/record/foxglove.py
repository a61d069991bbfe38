"""Builders of the foxglove.* and ROS 2 messages of the episode file, from numpy arrays.

* ``/tf``: :func:`frame_transforms` (``foxglove.FrameTransforms``);
* ``/camera/color``: :func:`compressed_image` (``foxglove.CompressedImage``, JPEG or PNG);
* ``/camera/depth``: :func:`depth_image` (``foxglove.RawImage``, ``16UC1`` millimetres, 0 = invalid);
* ``/camera/calibration``: :func:`camera_calibration` (``foxglove.CameraCalibration``, plumb_bob);
* ``/robot_description``: :func:`ros2_string_cdr` (``std_msgs/msg/String`` in CDR).

Stamps are int64 nanoseconds of simulation time; they become ``google.protobuf.Timestamp``.
"""

from __future__ import annotations

import struct
from typing import Iterable, Literal

import cv2
import numpy as np
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.timestamp_pb2 import Timestamp

from mrg_pipeline.errors import RecordingError
from mrg_pipeline.types import CameraIntrinsics, Pose

#: CDR encapsulation header: representation identifier CDR_LE (0x0001), options 0.
CDR_LE_HEADER = b"\x00\x01\x00\x00"
#: Largest depth a 16UC1 millimetre image can hold, in metres.
MAX_DEPTH_M = 65.535


def timestamp(stamp_ns: int) -> Timestamp:
    """A protobuf Timestamp of ``stamp_ns`` nanoseconds (non-negative)."""
    if stamp_ns < 0:
        raise RecordingError(f"negative timestamp {stamp_ns} ns")
    seconds, nanos = divmod(int(stamp_ns), 1_000_000_000)
    return Timestamp(seconds=seconds, nanos=nanos)


def frame_transform(stamp_ns: int, parent: str, child: str, pose: Pose) -> FrameTransform:
    """One transform ``parent <- child`` (the child frame's pose in the parent frame)."""
    msg = FrameTransform(parent_frame_id=parent, child_frame_id=child)
    msg.timestamp.CopyFrom(timestamp(stamp_ns))
    msg.translation.x, msg.translation.y, msg.translation.z = (float(v) for v in pose.p)
    w, x, y, z = (float(v) for v in pose.q)
    msg.rotation.x, msg.rotation.y, msg.rotation.z, msg.rotation.w = x, y, z, w
    return msg


def frame_transforms(stamp_ns: int, transforms: Iterable[tuple[str, str, Pose]]) -> FrameTransforms:
    """A ``foxglove.FrameTransforms`` of ``(parent, child, pose)`` triples, all at ``stamp_ns``."""
    msg = FrameTransforms()
    for parent, child, pose in transforms:
        msg.transforms.append(frame_transform(stamp_ns, parent, child, pose))
    return msg


def compressed_image(
    stamp_ns: int,
    frame_id: str,
    rgb: np.ndarray,
    format: Literal["jpeg", "png"] = "jpeg",
    jpeg_quality: int = 90,
) -> CompressedImage:
    """A ``foxglove.CompressedImage`` of an RGB ``uint8`` (H, W, 3) image, JPEG or PNG encoded."""
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise RecordingError(f"colour image must be uint8 HxWx3, got {rgb.dtype} {rgb.shape}")
    bgr = np.ascontiguousarray(rgb[:, :, ::-1])
    if format == "jpeg":
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
    elif format == "png":
        ok, buf = cv2.imencode(".png", bgr)
    else:
        raise RecordingError(f"image format must be 'jpeg' or 'png', got {format!r}")
    if not ok:
        raise RecordingError(f"cv2 could not encode a {rgb.shape} image as {format}")
    msg = CompressedImage(frame_id=frame_id, data=buf.tobytes(), format=format)
    msg.timestamp.CopyFrom(timestamp(stamp_ns))
    return msg


def depth_to_mm(depth_m: np.ndarray) -> np.ndarray:
    """Metres → ``uint16`` millimetres (rounded); 0 for no reading (< 0.5 mm, NaN, inf, > 65.535 m)."""
    with np.errstate(invalid="ignore", over="ignore"):
        mm_float = np.rint(np.asarray(depth_m, dtype=np.float64) * 1000.0)
        valid = np.isfinite(mm_float) & (mm_float >= 1.0) & (mm_float <= 65535.0)
    mm = np.zeros(mm_float.shape, dtype=np.uint16)
    mm[valid] = mm_float[valid].astype(np.uint16)
    return mm


def depth_image(stamp_ns: int, frame_id: str, depth_m: np.ndarray) -> RawImage:
    """A ``foxglove.RawImage`` ``16UC1`` (little-endian millimetres, 0 = invalid) of a depth map."""
    depth_m = np.asarray(depth_m)
    if depth_m.ndim != 2:
        raise RecordingError(f"depth image must be HxW, got shape {depth_m.shape}")
    mm = depth_to_mm(depth_m).astype("<u2", copy=False)
    height, width = mm.shape
    msg = RawImage(
        frame_id=frame_id,
        width=width,
        height=height,
        encoding="16UC1",
        step=width * 2,
        data=mm.tobytes(),
    )
    msg.timestamp.CopyFrom(timestamp(stamp_ns))
    return msg


def depth_from_raw(msg: RawImage) -> np.ndarray:
    """Inverse of :func:`depth_image`: float32 metres (0 where invalid)."""
    if msg.encoding != "16UC1":
        raise RecordingError(f"depth image encoding must be 16UC1, got {msg.encoding!r}")
    mm = np.frombuffer(msg.data, dtype="<u2").reshape(msg.height, msg.step // 2)[:, : msg.width]
    return mm.astype(np.float32) / 1000.0


def camera_calibration(stamp_ns: int, frame_id: str, intrinsics: CameraIntrinsics) -> CameraCalibration:
    """A ``foxglove.CameraCalibration`` of a distortion-free pinhole (``plumb_bob``, D = 0).

    ``K`` is the 3×3 intrinsic matrix and ``P`` the 3×4 projection ``[K | 0]``, both row-major;
    ``R`` is the identity (a monocular camera).
    """
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    msg = CameraCalibration(
        frame_id=frame_id,
        width=int(intrinsics.width),
        height=int(intrinsics.height),
        distortion_model="plumb_bob",
        D=[0.0, 0.0, 0.0, 0.0, 0.0],
        K=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        P=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    )
    msg.timestamp.CopyFrom(timestamp(stamp_ns))
    return msg


def ros2_string_cdr(text: str) -> bytes:
    """A ``std_msgs/msg/String`` serialised as CDR little-endian (the ``cdr`` message encoding).

    Layout: the encapsulation header ``00 01 00 00``, a uint32 length counting the terminating
    NUL, the UTF-8 bytes, the NUL, then zero padding to a multiple of 4 bytes of payload.
    """
    data = text.encode("utf-8") + b"\x00"
    body = struct.pack("<I", len(data)) + data
    body += b"\x00" * (-len(body) % 4)
    return CDR_LE_HEADER + body


def ros2_string_from_cdr(payload: bytes) -> str:
    """Inverse of :func:`ros2_string_cdr` (little-endian CDR only)."""
    if len(payload) < 8 or payload[:2] != CDR_LE_HEADER[:2]:
        raise RecordingError("not a little-endian CDR std_msgs/msg/String payload")
    (length,) = struct.unpack_from("<I", payload, 4)
    if length < 1 or 8 + length > len(payload):
        raise RecordingError("CDR string length runs past the end of the payload")
    return payload[8 : 8 + length - 1].decode("utf-8")
