"""The episode writer: one MCAP file per episode, written atomically (DESIGN §8).

Life of a file
--------------
``EpisodeWriter("ep.mcap", info)`` opens ``ep.mcap.partial`` and writes the header and the
``episode`` metadata record. Messages go in with :meth:`EpisodeWriter.write_proto` and
:meth:`EpisodeWriter.write_robot_description`. :meth:`EpisodeWriter.close` writes the
``result`` metadata record, the summary (schemas, channels, statistics, chunk and metadata
indexes) and the footer, fsyncs and renames ``ep.mcap.partial`` → ``ep.mcap``. So a file
without the ``.partial`` suffix is always complete; a ``.partial`` file is what a crash left
(the reader recovers its whole chunks). :meth:`EpisodeWriter.abort` deletes the ``.partial``.

Used as a context manager, the writer closes the file whatever happens inside the block:

* the block ends normally and :meth:`close` was not called → ``result`` ``{"status": "finished"}``;
* ``KeyboardInterrupt`` (Ctrl-C) or ``SystemExit`` → ``{"status": "interrupted", "error": ...}``;
* any other exception → ``{"status": "failed", "error": "<type>: <message>"}``, unless it is a
  Ctrl-C that a C extension turned into another exception (:mod:`mrg_pipeline.interrupts`):
  then ``interrupted``;

and the file is renamed to its final name in every case (the exception still propagates), so
an interrupted episode is a readable, complete file whose ``result`` says it was interrupted.
The one exception: when the interrupt lands *inside* a write (the bytes on disk may end in a
half-written record), the file is left as ``PATH.partial`` for the reader to recover, rather
than finished on top of a possibly torn record.
A runner that wants SIGTERM to behave like Ctrl-C installs a handler that raises
``KeyboardInterrupt``. After :meth:`abort` the block's end does nothing.

Chunking
--------
zstd chunks of about ``chunk_size`` (1 MiB) bytes. Image topics (``/camera/color``,
``/camera/depth``) and small topics (everything else) never share a chunk: image messages go
straight into the open MCAP chunk, small messages are buffered here and written as chunks of
their own — the open image chunk is finalised first, then the buffered small messages are
written and their chunk finalised. The small buffer is written out when it holds
``chunk_size`` bytes, when it spans ``small_flush_ns`` (1 s) of log time (checked on every
write, image or small, and against the log time of that write), and on close. The chunk index
in the summary lists, per chunk, the channels it holds (``message_index_offsets``), so a reader
of small topics seeks past every image chunk. Channels and schemas are registered when their
first message is written to a chunk, so each lands in the chunk of its first message.

This uses only the public API of ``mcap.writer.Writer``: its ``flush()`` finalises the chunk in
progress, which is all the separation needs. Log times are simulation time in nanoseconds;
chunks of the two kinds overlap in time, which MCAP allows (readers merge by log time).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Mapping

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType
from mcap.writer import Writer as McapWriter
from mcap_protobuf.schema import build_file_descriptor_set

import mrg_pipeline
from mrg_pipeline import interrupts
from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.foxglove import ros2_string_cdr

PARTIAL_SUFFIX = ".partial"
DEFAULT_CHUNK_SIZE = 1024 * 1024
DEFAULT_SMALL_FLUSH_NS = 1_000_000_000

STATUS_FINISHED = "finished"
STATUS_INTERRUPTED = "interrupted"
STATUS_FAILED = "failed"


def partial_path(path: str | os.PathLike[str]) -> Path:
    """The name a file is written under until it is complete: ``PATH.partial``."""
    final = Path(path)
    return final.with_name(final.name + PARTIAL_SUFFIX)


def metadata_strings(data: Mapping[str, Any]) -> dict[str, str]:
    """MCAP metadata values are strings: str as is, bool as true/false, mappings and lists as JSON."""
    out: dict[str, str] = {}
    for key, value in data.items():
        if isinstance(value, str):
            out[str(key)] = value
        elif isinstance(value, bool):
            out[str(key)] = "true" if value else "false"
        elif isinstance(value, (int, float)):
            out[str(key)] = repr(value)
        elif value is None:
            out[str(key)] = ""
        else:
            out[str(key)] = json.dumps(value, sort_keys=True, default=str)
    return out


class EpisodeWriter:
    """Writes one episode file; see the module docstring for the file's life and chunking.

    :param path: the final path, ending with ``.mcap``; the file is written as ``PATH.partial``.
    :param info: the ``episode`` metadata record (episode id, parent id, scene, split, method,
        seed, git revision, checkpoint hashes...). ``schema_version``, ``package_version`` and
        ``writer`` are added when absent. Non-string values are converted
        (:func:`metadata_strings`).
    :param chunk_size: target uncompressed chunk size in bytes.
    :param small_flush_ns: the most log time the buffered small messages may span.

    Not thread-safe: one writer per thread.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        info: Mapping[str, Any],
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        small_flush_ns: int = DEFAULT_SMALL_FLUSH_NS,
    ) -> None:
        self._final = Path(path)
        if self._final.suffix != ".mcap":
            raise RecordingError(f"{self._final}: an episode file name must end with .mcap")
        self._partial = partial_path(self._final)
        self._chunk_size = int(chunk_size)
        self._small_flush_ns = int(small_flush_ns)
        self._closed = False
        self._busy = False  # inside a write to the MCAP stream (see __exit__)
        self._channels: dict[str, int] = {}  # topic -> channel id (registered)
        self._schema_ids: dict[str, int] = {}  # schema name -> schema id (registered)
        self._topic_schema: dict[str, str] = {}  # topic -> schema name (fixed on first write)
        self._sequence: dict[str, int] = {}
        self._small: list[tuple[str, Any, bytes, int, int]] = []  # topic, schema, data, log, pub
        self._small_bytes = 0
        self._small_start_ns = 0
        self._message_count = 0
        try:
            self._partial.parent.mkdir(parents=True, exist_ok=True)
            self._stream: IO[bytes] = open(self._partial, "wb")
        except OSError as err:
            raise RecordingError(f"{self._partial}: cannot create the episode file: {err}") from err
        self._mcap = McapWriter(
            self._stream, chunk_size=self._chunk_size, compression=CompressionType.ZSTD
        )
        library = f"mrg-pipeline/{mrg_pipeline.__version__} {LIBRARY_IDENTIFIER}"
        self._mcap.start(profile="", library=library)
        episode = {
            "schema_version": topics.SCHEMA_VERSION,
            "package_version": mrg_pipeline.__version__,
            "writer": library,
        }
        episode.update(metadata_strings(info))
        self._mcap.add_metadata(topics.META_EPISODE, episode)
        self._stream.flush()

    # -- properties -------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The final path of the file (exists only once closed)."""
        return self._final

    @property
    def partial_path(self) -> Path:
        """The path the file is written under until closed."""
        return self._partial

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def message_count(self) -> int:
        """Messages accepted so far (buffered ones included)."""
        return self._message_count

    # -- writing ----------------------------------------------------------------------------

    def write_proto(
        self, topic: str, msg: Any, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Write a protobuf message on ``topic`` at ``log_time_ns`` (sim time, ns).

        A topic of the DESIGN §8 table must carry its schema; any topic keeps the schema of its
        first message.
        """
        schema_name = type(msg).DESCRIPTOR.full_name
        self._check_topic(topic, schema_name)
        self._write(topic, type(msg), msg.SerializeToString(), log_time_ns, publish_time_ns)

    def write_robot_description(self, urdf_text: str, t_ns: int) -> None:
        """Write the URDF on ``/robot_description`` as a CDR ``std_msgs/msg/String``."""
        self._check_topic(topics.ROBOT_DESCRIPTION, topics.ROS2_STRING_SCHEMA)
        self._write(topics.ROBOT_DESCRIPTION, None, ros2_string_cdr(urdf_text), t_ns, None)

    def write_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """Write a metadata record (values converted to strings by :func:`metadata_strings`)."""
        self._check_open()
        if name in (topics.META_EPISODE, topics.META_RESULT):
            raise RecordingError(f"metadata record {name!r} is written by the writer itself")
        self._busy = True
        self._mcap.add_metadata(name, metadata_strings(data))
        self._busy = False

    def close(self, result: Mapping[str, Any] | None = None) -> Path:
        """Finish the file: the ``result`` record, summary and footer; rename to the final path.

        ``result`` gets ``status`` = ``"finished"`` unless it has a status. Returns the final path.
        """
        self._check_open()
        record = {"status": STATUS_FINISHED}
        record.update(metadata_strings(result or {}))
        try:
            self._flush_small()
            self._mcap.add_metadata(topics.META_RESULT, record)
            self._mcap.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
            self._stream.close()
            os.replace(self._partial, self._final)
        except OSError as err:
            self._closed = True
            self._stream.close()
            raise RecordingError(f"{self._partial}: cannot finish the episode file: {err}") from err
        self._closed = True
        return self._final

    def abort(self) -> None:
        """Discard the file: close it and delete the ``.partial`` (no-op once closed)."""
        if self._closed:
            return
        self._closed = True
        self._stream.close()
        self._partial.unlink(missing_ok=True)

    # -- context manager --------------------------------------------------------------------

    def __enter__(self) -> "EpisodeWriter":
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._closed:
            return
        if exc is None:
            self.close()
            return
        if self._busy:  # torn write: keep the .partial, do not finish on top of it
            self._closed = True
            self._stream.close()
            return
        if isinstance(exc, Exception) and not interrupts.received():
            result = {"status": STATUS_FAILED, "error": f"{type(exc).__name__}: {exc}"}
        else:
            result = {"status": STATUS_INTERRUPTED, "error": type(exc).__name__}
        try:
            self.close(result)
        except Exception:  # the original exception matters more; the .partial stays behind
            pass

    # -- internals --------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise RecordingError(f"{self._final}: the episode file is already closed")

    def _check_topic(self, topic: str, schema_name: str) -> None:
        self._check_open()
        expected = self._topic_schema.get(topic) or topics.SCHEMAS.get(topic)
        if expected is not None and expected != schema_name:
            raise RecordingError(f"topic {topic} carries {expected}, not {schema_name}")
        self._topic_schema[topic] = schema_name

    def _write(
        self, topic: str, msg_class: Any, data: bytes, log_ns: int, pub_ns: int | None
    ) -> None:
        log_ns = int(log_ns)
        pub_ns = log_ns if pub_ns is None else int(pub_ns)
        if log_ns < 0:
            raise RecordingError(f"{topic}: negative log time {log_ns} ns")
        self._busy = True
        self._message_count += 1
        if self._small and log_ns - self._small_start_ns >= self._small_flush_ns:
            self._flush_small()
        if topics.is_image_topic(topic):
            self._emit(topic, msg_class, data, log_ns, pub_ns)
        else:
            if not self._small:
                self._small_start_ns = log_ns
            self._small_start_ns = min(self._small_start_ns, log_ns)
            self._small.append((topic, msg_class, data, log_ns, pub_ns))
            self._small_bytes += len(data)
            if self._small_bytes >= self._chunk_size:
                self._flush_small()
        self._busy = False

    def _flush_small(self) -> None:
        """Write the buffered small messages as chunk(s) of their own, then flush the stream."""
        if not self._small:
            return
        self._mcap.flush()  # finalise the open image chunk, if any
        for topic, msg_class, data, log_ns, pub_ns in self._small:
            self._emit(topic, msg_class, data, log_ns, pub_ns)
        self._small.clear()
        self._small_bytes = 0
        self._mcap.flush()  # finalise the small chunk

    def _emit(self, topic: str, msg_class: Any, data: bytes, log_ns: int, pub_ns: int) -> None:
        channel_id = self._channels.get(topic)
        if channel_id is None:
            channel_id = self._register(topic, msg_class)
        seq = self._sequence.get(topic, 0)
        self._sequence[topic] = seq + 1
        self._mcap.add_message(
            channel_id=channel_id, log_time=log_ns, data=data, publish_time=pub_ns, sequence=seq
        )

    def _register(self, topic: str, msg_class: Any) -> int:
        if msg_class is None:  # the ROS 2 std_msgs/msg/String of /robot_description
            name, encoding = topics.ROS2_STRING_SCHEMA, MessageEncoding.CDR
        else:
            name, encoding = msg_class.DESCRIPTOR.full_name, MessageEncoding.Protobuf
        schema_id = self._schema_ids.get(name)
        if schema_id is None:
            if msg_class is None:
                schema_id = self._mcap.register_schema(
                    name=name,
                    encoding=SchemaEncoding.ROS2,
                    data=topics.ROS2_STRING_SCHEMA_TEXT.encode(),
                )
            else:
                schema_id = self._mcap.register_schema(
                    name=name,
                    encoding=SchemaEncoding.Protobuf,
                    data=build_file_descriptor_set(msg_class).SerializeToString(),
                )
            self._schema_ids[name] = schema_id
        channel_id = self._mcap.register_channel(
            topic=topic, message_encoding=encoding, schema_id=schema_id
        )
        self._channels[topic] = channel_id
        return channel_id
