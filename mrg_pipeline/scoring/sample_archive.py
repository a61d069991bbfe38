"""Small copies of real episodes for a sample archive: the images downscaled, the rest as is.

:func:`rewrite_episode` copies an episode file through a per-message transform (also what
tests use to derive varied episodes from a synthetic one); :func:`downscale_episode` rewrites an episode file message by message, in log-time order:

* ``/camera/color`` (``foxglove.CompressedImage``) is decoded, resized by ``color_scale``
  (area interpolation) and re-encoded as JPEG of ``jpeg_quality``;
* ``/camera/depth`` (``foxglove.RawImage`` 16UC1) keeps every ``depth_factor``-th pixel of
  every ``depth_factor``-th row (nearest neighbour: no depth is averaged across an edge);
* every other message (``/camera/calibration`` and the image boxes of ``/gt/mrg``,
  ``/mrg/graph``, ``/task`` included, so scoring gives the same numbers), the ``episode``
  metadata (plus ``downscaled_from`` and ``downscale``), other metadata records and the
  ``result`` record are copied unchanged.

Replaying a downscaled file shows the smaller images against the original calibration; it is
meant for scoring, not for looking at.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import cv2
import numpy as np
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage

from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.foxglove import ros2_string_from_cdr
from mrg_pipeline.record.reader import EpisodeReader
from mrg_pipeline.record.writer import EpisodeWriter


@dataclass(frozen=True)
class DownscaledEpisode:
    """What :func:`downscale_episode` wrote."""

    path: Path
    source_size: int
    size: int
    images: int  # colour and depth messages rewritten
    messages: int  # messages written


def _small_color(msg: CompressedImage, scale: float, quality: int) -> CompressedImage:
    bgr = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise RecordingError(f"a /camera/color image ({msg.format}) does not decode")
    h, w = bgr.shape[:2]
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    small = cv2.resize(bgr, size, interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RecordingError("cv2 could not re-encode a /camera/color image")
    out = CompressedImage()
    out.CopyFrom(msg)
    out.data, out.format = buf.tobytes(), "jpeg"
    return out


def _small_depth(msg: RawImage, factor: int) -> RawImage:
    if msg.encoding != "16UC1":
        raise RecordingError(f"/camera/depth encoding {msg.encoding!r}, expected 16UC1")
    if msg.step < 2 * msg.width or len(msg.data) < msg.step * msg.height:
        raise RecordingError("/camera/depth image smaller than its width, height and step say")
    rows = np.frombuffer(msg.data, dtype="<u2", count=msg.height * (msg.step // 2)).reshape(msg.height, msg.step // 2)
    small = np.ascontiguousarray(rows[::factor, : msg.width : factor])
    out = RawImage()
    out.CopyFrom(msg)
    out.height, out.width = small.shape
    out.step = 2 * small.shape[1]
    out.data = small.astype("<u2", copy=False).tobytes()
    return out


#: ``transform(topic, message) -> message`` (a replacement, the same one, or None to drop it).
Transform = Callable[[str, Any], Any]


def rewrite_episode(
    source: str | os.PathLike[str],
    dest: str | os.PathLike[str],
    transform: Transform,
    info: Mapping[str, Any] | None = None,
    result: Mapping[str, Any] | None = None,
) -> DownscaledEpisode:
    """Copy ``source`` to ``dest`` (``.mcap``) message by message through ``transform``.

    ``info`` entries replace those of the ``episode`` record, ``result`` ones those of the
    ``result`` record. The ``/robot_description`` URDF is always copied unchanged. Raises
    :class:`RecordingError` for an unreadable or partial source.
    """
    src, dst = Path(source), Path(dest)
    if dst.exists() and src.resolve() == dst.resolve():
        raise RecordingError(f"{dst}: the copy must not overwrite its source")
    reader = EpisodeReader(src)
    if reader.partial:
        raise RecordingError(f"{src}: partial episode ({reader.problem}); copy complete files only")
    episode = dict(reader.episode)
    episode.update(info or {})
    final = dict(reader.result)
    final.update(result or {})
    writer = EpisodeWriter(dst, episode)
    images = messages = 0
    try:
        for name, data in reader.metadata().items():
            if name not in (topics.META_EPISODE, topics.META_RESULT):
                writer.write_metadata(name, data)
        for item in reader.messages(None):
            if item.topic == topics.ROBOT_DESCRIPTION:
                writer.write_robot_description(ros2_string_from_cdr(item.message), item.log_time_ns)
                messages += 1
                continue
            if isinstance(item.message, (bytes, bytearray)):
                raise RecordingError(f"{src}: {item.topic} is not protobuf; cannot copy it")
            msg = transform(item.topic, item.message)
            if msg is None:
                continue
            images += msg is not item.message and topics.is_image_topic(item.topic)
            writer.write_proto(item.topic, msg, item.log_time_ns)
            messages += 1
        path = writer.close(final)
    except BaseException:
        writer.abort()
        raise
    return DownscaledEpisode(path, reader.file_size, path.stat().st_size, images, messages)


def downscale_episode(
    source: str | os.PathLike[str],
    dest: str | os.PathLike[str],
    *,
    color_scale: float = 0.5,
    jpeg_quality: int = 70,
    depth_factor: int = 4,
) -> DownscaledEpisode:
    """Write ``dest`` (``.mcap``): ``source`` with smaller images (see the module doc).

    Raises :class:`RecordingError` for an unreadable or partial source.
    """
    if not 0.0 < color_scale <= 1.0:
        raise ValueError(f"color_scale must be in (0, 1], got {color_scale}")
    if depth_factor < 1:
        raise ValueError(f"depth_factor must be >= 1, got {depth_factor}")

    def smaller(topic: str, msg: Any) -> Any:
        if topic == topics.CAMERA_COLOR:
            return _small_color(msg, color_scale, jpeg_quality)
        if topic == topics.CAMERA_DEPTH:
            return _small_depth(msg, depth_factor)
        return msg

    info = {"downscaled_from": Path(source).name,
            "downscale": f"color x{color_scale:g} jpeg q{jpeg_quality}, depth 1/{depth_factor}"}
    return rewrite_episode(source, dest, smaller, info=info)


#: The scenes × methods of ``episodes/archive``: one scene per split (pour, cut, contain), each
#: with the four methods (12 files, about 10 MB).
ARCHIVE_SCENES = ("paper-seen-06", "paper-intra-03", "paper-inter-08")
ARCHIVE_METHODS = ("oracle", "arnet", "dkg", "as")


def build_archive(out_dir: Path, scenes=ARCHIVE_SCENES, methods=ARCHIVE_METHODS,
                  from_run: Path | None = None) -> list[DownscaledEpisode]:
    """A downscaled copy of every scene × method episode. With ``from_run`` (a folder of
    ``mrg-bench``/``mrg-run`` recordings named ``<scene>_<method>.mcap``) a complete recording
    found there is copied; the others are run with ``mrg-run``'s runner first."""
    import tempfile

    from tqdm import tqdm

    from mrg_pipeline.episode import run_episode
    from mrg_pipeline.scene.spec import load_scene

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene, method in tqdm([(s, m) for s in scenes for m in methods], desc="archive episodes"):
            name = f"{scene}_{method}"
            full = from_run / f"{name}.mcap" if from_run is not None else None
            if full is None or not full.is_file() or EpisodeReader(full).partial:
                full = run_episode(load_scene(scene), method, Path(tmp) / f"{name}.mcap").path
            written.append(downscale_episode(full, out_dir / f"{name}.mcap"))
    return written


def main(argv: list[str] | None = None) -> int:
    """``python -m mrg_pipeline.scoring.sample_archive [--out episodes/archive] [--from-run DIR]``."""
    import argparse

    p = argparse.ArgumentParser(description="Build the sample archive of small real episodes for mrg-score.")
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[2] / "episodes" / "archive")
    p.add_argument("--from-run", type=Path, default=None,
                   help="copy the recordings <scene>_<method>.mcap of this folder instead of re-running them")
    args = p.parse_args(argv)
    for ep in build_archive(args.out, from_run=args.from_run):
        print(f"{ep.path.name}: {ep.size / 1024:.0f} KiB (from {ep.source_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
