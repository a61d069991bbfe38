"""The episode reader: indexed reading of complete files, recovery of cut-short ones.

A complete file (footer, summary) is read through its summary: :meth:`EpisodeReader.messages`
with a set of topics reads only the chunks whose chunk-index entry lists one of those topics'
channels, so reading the small topics skips the image chunks (see
:mod:`mrg_pipeline.record.writer`). A file without a readable summary (a crash, a cut, a
corrupted tail) is scanned record by record from the start; every whole chunk before the
damage is recovered (its CRC checked), the reader is marked ``partial`` and ``problem`` says
what was wrong. A ``.partial`` file, or one without a ``result`` record, is also ``partial``.

Every parse of untrusted bytes is bounded by the file's size and the record's length, so a
damaged file gives a :class:`~mrg_pipeline.errors.RecordingError` or a partial read, never a
crash or a huge allocation.

Decoding: protobuf messages of the project's own schemas (``mrg.*``) and of the foxglove
schemas are decoded with the installed generated classes (fast, and ``isinstance`` works);
any other protobuf schema with the FileDescriptorSet embedded in the file. Messages of other
encodings (the CDR ``/robot_description``) are yielded as their raw bytes;
:meth:`EpisodeReader.robot_description` decodes that one.
"""

from __future__ import annotations

import heapq
import io
import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Callable, Iterable, Iterator, NamedTuple

import zstandard
from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.message import DecodeError
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    Footer,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
)
from mcap_protobuf.decoder import DecoderFactory

from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.foxglove import ros2_string_from_cdr
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.writer import PARTIAL_SUFFIX

MAGIC = b"\x89MCAP0\r\n"
#: A Footer record: opcode (1) + length (8) + summary_start, summary_offset_start (8 + 8) + crc (4).
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4
#: Refuse to decompress chunks claiming more than this (a corrupted size field).
MAX_CHUNK_UNCOMPRESSED = 1 << 30


def _known_classes() -> dict[str, Any]:
    classes: dict[str, Any] = {}
    for name in mrg_pb2.DESCRIPTOR.message_types_by_name:
        cls = getattr(mrg_pb2, name)
        classes[cls.DESCRIPTOR.full_name] = cls
    for cls in (FrameTransforms, CompressedImage, RawImage, CameraCalibration):
        classes[cls.DESCRIPTOR.full_name] = cls
    return classes


_KNOWN_CLASSES = _known_classes()


class EpisodeMessage(NamedTuple):
    """One message of an episode: ``(topic, schema name, log time ns, decoded message)``."""

    topic: str
    schema: str
    log_time_ns: int
    message: Any  # a protobuf message, or bytes for non-protobuf encodings


class _Damage(Exception):
    """Bytes that do not parse; carries the file offset where reading stopped."""

    def __init__(self, offset: int, what: str) -> None:
        super().__init__(f"{what} at byte {offset}")
        self.offset, self.what = offset, what


class _StrictStream(ReadDataStream):
    """A ReadDataStream over bytes that fails on a short read instead of returning less."""

    def __init__(self, data: bytes) -> None:
        super().__init__(io.BytesIO(data))

    def read(self, length: int) -> bytes:
        data = super().read(length)
        if len(data) != length:
            raise EndOfFile()
        return data


class _CountingFile(io.RawIOBase):
    """Wraps a binary file and counts the bytes read through it."""

    def __init__(self, raw: IO[bytes], counter: list[int]) -> None:
        self._raw, self._counter = raw, counter

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def read(self, size: int = -1) -> bytes:
        data = self._raw.read(size)
        self._counter[0] += len(data)
        return data

    def readinto(self, buffer: Any) -> int:
        data = self._raw.read(len(buffer))
        buffer[: len(data)] = data
        self._counter[0] += len(data)
        return len(data)

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        return self._raw.seek(offset, whence)

    def tell(self) -> int:
        return self._raw.tell()

    def close(self) -> None:
        self._raw.close()
        super().close()


@dataclass
class _ChunkRef:
    """Where a chunk is and what it holds (from the chunk index, or found by the scan)."""

    offset: int  # of the Chunk record (its opcode byte)
    length: int  # of the whole record
    start_ns: int
    end_ns: int
    channels: frozenset[int]  # empty = unknown, must be read


@dataclass
class _Layout:
    """What the reader knows of a file: schemas, channels, chunks, metadata, counts."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunks: list[_ChunkRef] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)  # channel id -> messages
    start_ns: int = 0
    end_ns: int = 0

    def define(self, record: Schema | Channel) -> None:
        """Register a schema or channel definition."""
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        else:
            self.channels[record.id] = record


def _parse(offset: int, what: str, fn: Callable[[], Any]) -> Any:
    try:
        return fn()
    except (EndOfFile, struct.error, UnicodeDecodeError, ValueError, KeyError, OverflowError) as err:
        raise _Damage(offset, f"malformed {what} ({type(err).__name__})") from None


def _read_definition(opcode: int, body: bytes, offset: int) -> Schema | Channel:
    """A Schema or Channel record's body, parsed (damage reported at ``offset``)."""
    if opcode == Opcode.SCHEMA:
        return _parse(offset, "schema", lambda: Schema.read(_StrictStream(body)))
    return _parse(offset, "channel", lambda: Channel.read(_StrictStream(body)))


def _decompress(chunk: Chunk, offset: int) -> bytes:
    """The records of a chunk, with its size and CRC checked."""
    size = chunk.uncompressed_size
    if size > MAX_CHUNK_UNCOMPRESSED:
        raise _Damage(offset, f"chunk claiming {size} uncompressed bytes")
    if chunk.compression == "zstd":
        try:
            declared = zstandard.frame_content_size(chunk.data)
        except zstandard.ZstdError:
            raise _Damage(offset, "chunk without a valid zstd frame header") from None
        if declared not in (-1, size):
            raise _Damage(offset, "chunk whose zstd frame size disagrees with its record")
        try:
            data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=size)
        except zstandard.ZstdError as err:
            raise _Damage(offset, f"chunk that does not decompress ({err})") from None
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise _Damage(offset, f"chunk with unsupported compression {chunk.compression!r}")
    if len(data) != size:
        raise _Damage(offset, "chunk of the wrong uncompressed size")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise _Damage(offset, "chunk failing its CRC")
    return data


def _chunk_records(data: bytes, offset: int) -> Iterator[tuple[int, Any]]:
    """``(opcode, record)`` for the Schema, Channel and Message records inside a chunk."""
    pos, end = 0, len(data)
    while pos < end:
        if end - pos < 9:
            raise _Damage(offset, "chunk with a truncated inner record")
        opcode = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        body_start = pos + 9
        if length > end - body_start:
            raise _Damage(offset, "chunk with an inner record past its end")
        body = data[body_start : body_start + length]
        pos = body_start + length
        if opcode == Opcode.MESSAGE:
            if length < 22:
                raise _Damage(offset, "chunk with a short message record")
            channel_id, sequence, log_time, publish_time = struct.unpack_from("<HIQQ", body, 0)
            yield opcode, (channel_id, log_time, body[22:])
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            yield opcode, _read_definition(opcode, body, offset)


class EpisodeReader:
    """Reads an episode file written by :class:`~mrg_pipeline.record.writer.EpisodeWriter`.

    Raises :class:`RecordingError` for a missing file, a file that is not MCAP, or an MCAP
    file of another tool (no ``episode`` metadata record).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._path = Path(path)
        self._counter = [0]
        self._decoders: dict[int, Callable[[bytes], Any]] = {}
        self._factory = DecoderFactory()
        self.partial = False
        self.problem = ""
        if not self._path.exists():
            raise RecordingError(f"{self._path}: no such episode file")
        if not self._path.is_file():
            raise RecordingError(f"{self._path}: not a file")
        try:
            self._size = self._path.stat().st_size
            with self._open() as f:
                if f.read(len(MAGIC)) != MAGIC:
                    raise RecordingError(f"{self._path}: not an MCAP file (bad magic bytes)")
                try:
                    self._layout = self._read_summary(f)
                except _Damage as err:
                    self._layout, stop = self._scan(f)
                    self.partial = True
                    self.problem = f"no readable summary ({err}); {stop}"
        except OSError as err:
            raise RecordingError(f"{self._path}: cannot read: {err}") from err
        if topics.META_EPISODE not in self._layout.metadata:
            if self.partial:
                raise RecordingError(
                    f"{self._path}: not a readable episode ({self.problem}; no 'episode' metadata)"
                )
            raise RecordingError(
                f"{self._path}: an MCAP file but not an mrg-pipeline episode (no 'episode' metadata)"
            )
        self._check_version()
        if not self.partial:
            if self._path.name.endswith(PARTIAL_SUFFIX):
                self.partial = True
                self.problem = "the file still has its .partial suffix (the writer did not finish)"
            elif topics.META_RESULT not in self._layout.metadata:
                self.partial = True
                self.problem = "no 'result' metadata record (the writer did not close the file)"

    # -- public API -------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        return self._path

    @property
    def bytes_read(self) -> int:
        """Bytes read from the file so far by this reader (opening included)."""
        return self._counter[0]

    @property
    def file_size(self) -> int:
        return self._size

    def metadata(self) -> dict[str, dict[str, str]]:
        """Metadata records by name (``episode``, ``result``, ...); a later record of a name wins."""
        return {name: dict(data) for name, data in self._layout.metadata.items()}

    @property
    def episode(self) -> dict[str, str]:
        return dict(self._layout.metadata[topics.META_EPISODE])

    @property
    def result(self) -> dict[str, str]:
        """The ``result`` record, or ``{}`` when the file has none (partial)."""
        return dict(self._layout.metadata.get(topics.META_RESULT, {}))

    def topics(self) -> dict[str, str]:
        """Topic → schema name of every channel found."""
        return {c.topic: self._schema_name(c) for c in self._layout.channels.values()}

    def counts(self) -> dict[str, int]:
        """Messages per topic (from the statistics record, or counted while recovering)."""
        out: dict[str, int] = {}
        for channel_id, n in self._layout.counts.items():
            channel = self._layout.channels.get(channel_id)
            if channel is not None:
                out[channel.topic] = out.get(channel.topic, 0) + n
        return out

    def time_range_ns(self) -> tuple[int, int]:
        """The (first, last) log time of the messages."""
        return self._layout.start_ns, self._layout.end_ns

    def messages(self, topics: Iterable[str] | str | None = None) -> Iterator[EpisodeMessage]:
        """Messages of ``topics`` (all when None) in log-time order (file order among equals).

        Only chunks holding one of the topics' channels are read. A damaged chunk of an
        otherwise complete file raises :class:`RecordingError` when it is reached.
        """
        wanted = {topics} if isinstance(topics, str) else (None if topics is None else set(topics))
        layout = self._layout
        channel_ids = {
            cid for cid, ch in layout.channels.items() if wanted is None or ch.topic in wanted
        }
        chunks = [
            c
            for c in layout.chunks
            if wanted is None or not c.channels or c.channels & channel_ids
        ]
        chunks.sort(key=lambda c: (c.start_ns, c.offset))
        heap: list[tuple[int, int, int, int, bytes]] = []
        with self._open() as f:
            for order, ref in enumerate(chunks):
                while heap and heap[0][0] < ref.start_ns:
                    yield self._decode(heapq.heappop(heap))
                for position, (channel_id, log_time, data) in enumerate(self._read_chunk(f, ref)):
                    if channel_id in channel_ids:
                        heapq.heappush(heap, (log_time, order, position, channel_id, data))
            while heap:
                yield self._decode(heapq.heappop(heap))

    def robot_description(self) -> str:
        """The URDF text of ``/robot_description`` ("" when the file has none)."""
        for item in self.messages(topics.ROBOT_DESCRIPTION):
            return ros2_string_from_cdr(item.message)
        return ""

    # -- opening ----------------------------------------------------------------------------

    def _open(self) -> _CountingFile:
        return _CountingFile(open(self._path, "rb", buffering=0), self._counter)

    def _read_at(self, f: IO[bytes], offset: int, length: int) -> bytes:
        f.seek(offset)
        data = f.read(length)
        if len(data) != length:
            raise _Damage(offset, "file ends inside a record")
        return data

    def _read_summary(self, f: IO[bytes]) -> _Layout:
        """The layout from the footer and summary section; :class:`_Damage` if unusable."""
        size = self._size
        if size < len(MAGIC) * 2 + FOOTER_RECORD_SIZE:
            raise _Damage(size, "file too short for a footer")
        tail = self._read_at(f, size - FOOTER_RECORD_SIZE - len(MAGIC), FOOTER_RECORD_SIZE + 8)
        if tail[-8:] != MAGIC or tail[0] != Opcode.FOOTER:
            raise _Damage(size, "no footer at the end of the file")
        footer = _parse(size, "footer", lambda: Footer.read(_StrictStream(tail[9:29])))
        summary_end = size - FOOTER_RECORD_SIZE - len(MAGIC)
        if footer.summary_start == 0 or not len(MAGIC) < footer.summary_start <= summary_end:
            raise _Damage(footer.summary_start, "footer without a usable summary offset")
        summary = self._read_at(f, footer.summary_start, summary_end - footer.summary_start)
        if footer.summary_crc:
            crc = zlib.crc32(summary + tail[:25])
            if crc != footer.summary_crc:
                raise _Damage(footer.summary_start, "summary failing its CRC")
        layout = _Layout()
        metadata_indexes: list[MetadataIndex] = []
        stats: Statistics | None = None
        for opcode, body, offset in self._records(summary, footer.summary_start):
            if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                layout.define(_read_definition(opcode, body, offset))
            elif opcode == Opcode.CHUNK_INDEX:
                index = _parse(offset, "chunk index", lambda b=body: ChunkIndex.read(_StrictStream(b)))
                if index.chunk_start_offset + index.chunk_length > footer.summary_start:
                    raise _Damage(offset, "chunk index pointing outside the data section")
                layout.chunks.append(
                    _ChunkRef(
                        offset=index.chunk_start_offset,
                        length=index.chunk_length,
                        start_ns=index.message_start_time,
                        end_ns=index.message_end_time,
                        channels=frozenset(index.message_index_offsets),
                    )
                )
            elif opcode == Opcode.METADATA_INDEX:
                metadata_indexes.append(
                    _parse(offset, "metadata index", lambda b=body: MetadataIndex.read(_StrictStream(b)))
                )
            elif opcode == Opcode.STATISTICS:
                stats = _parse(offset, "statistics", lambda b=body: Statistics.read(_StrictStream(b)))
        for channel in layout.channels.values():
            if channel.schema_id and channel.schema_id not in layout.schemas:
                raise _Damage(footer.summary_start, f"channel {channel.topic} without its schema")
        for index in metadata_indexes:
            if index.offset + index.length > footer.summary_start or index.length < 9:
                raise _Damage(index.offset, "metadata index pointing outside the data section")
            record = self._read_at(f, index.offset, index.length)
            if record[0] != Opcode.METADATA:
                raise _Damage(index.offset, "metadata index not pointing at a metadata record")
            meta = _parse(index.offset, "metadata", lambda r=record: Metadata.read(_StrictStream(r[9:])))
            layout.metadata[meta.name] = dict(meta.metadata)
        if stats is not None:
            layout.counts = dict(stats.channel_message_counts)
            layout.start_ns, layout.end_ns = stats.message_start_time, stats.message_end_time
        return layout

    @staticmethod
    def _records(data: bytes, base: int) -> Iterator[tuple[int, bytes, int]]:
        """``(opcode, body, file offset)`` of the records of an in-memory section."""
        pos = 0
        while pos < len(data):
            if len(data) - pos < 9:
                raise _Damage(base + pos, "truncated record")
            opcode = data[pos]
            (length,) = struct.unpack_from("<Q", data, pos + 1)
            if length > len(data) - pos - 9:
                raise _Damage(base + pos, "record running past its section")
            yield opcode, data[pos + 9 : pos + 9 + length], base + pos
            pos += 9 + length

    def _scan(self, f: IO[bytes]) -> tuple[_Layout, str]:
        """Recover what precedes the damage by reading records from the start.

        Returns the layout of every whole, valid chunk and metadata record, and a sentence
        saying where and why the scan stopped.
        """
        layout = _Layout()
        pos = len(MAGIC)
        f.seek(pos)
        reader = io.BufferedReader(f, buffer_size=1 << 20)  # type: ignore[arg-type]
        while True:
            head = reader.read(9)
            if len(head) == 0:
                stop = f"the file ends at byte {pos} without a summary (cut short)"
                break
            if len(head) < 9:
                stop = f"the file is cut inside a record header at byte {pos}"
                break
            opcode = head[0]
            (length,) = struct.unpack_from("<Q", head, 1)
            if length > self._size - pos - 9:
                stop = f"the file is cut inside a record at byte {pos} (recovered the whole chunks before it)"
                break
            body = reader.read(length)
            if len(body) != length:
                stop = f"the file is cut inside a record at byte {pos}"
                break
            try:
                if opcode == Opcode.CHUNK:
                    self._scan_chunk(layout, body, pos, 9 + length)
                elif opcode == Opcode.METADATA:
                    meta = _parse(pos, "metadata", lambda b=body: Metadata.read(_StrictStream(b)))
                    layout.metadata[meta.name] = dict(meta.metadata)
                elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                    layout.define(_read_definition(opcode, body, pos))
                elif opcode == Opcode.DATA_END:
                    stop = f"the data section is whole but the summary after byte {pos} is damaged"
                    break
                elif opcode == Opcode.FOOTER:
                    stop = f"a footer at byte {pos} without a usable summary"
                    break
                elif opcode == 0 or Opcode.DATA_END < opcode < 0x80:
                    raise _Damage(pos, f"invalid record opcode {opcode:#04x}")
            except _Damage as err:
                stop = f"damage: {err} (recovered the whole chunks before it)"
                break
            pos += 9 + length
        return layout, stop

    def _scan_chunk(self, layout: _Layout, body: bytes, pos: int, length: int) -> None:
        chunk = _parse(pos, "chunk", lambda: Chunk.read(_StrictStream(body)))
        data = _decompress(chunk, pos)
        channels: set[int] = set()
        counts: dict[int, int] = {}
        schemas: dict[int, Schema] = {}
        new_channels: dict[int, Channel] = {}
        start, end = None, None
        for opcode, record in _chunk_records(data, pos):
            if opcode == Opcode.SCHEMA:
                schemas[record.id] = record
            elif opcode == Opcode.CHANNEL:
                new_channels[record.id] = record
            else:
                channel_id, log_time, _ = record
                if channel_id not in layout.channels and channel_id not in new_channels:
                    raise _Damage(pos, f"message on unknown channel {channel_id}")
                channels.add(channel_id)
                counts[channel_id] = counts.get(channel_id, 0) + 1
                start = log_time if start is None else min(start, log_time)
                end = log_time if end is None else max(end, log_time)
        # the chunk is whole and valid: keep it
        layout.schemas.update(schemas)
        layout.channels.update(new_channels)
        for channel_id, n in counts.items():
            layout.counts[channel_id] = layout.counts.get(channel_id, 0) + n
        if start is not None and end is not None:
            if not layout.chunks:
                layout.start_ns, layout.end_ns = start, end
            layout.start_ns, layout.end_ns = min(layout.start_ns, start), max(layout.end_ns, end)
            layout.chunks.append(_ChunkRef(pos, length, start, end, frozenset(channels)))

    # -- reading messages -------------------------------------------------------------------

    def _read_chunk(self, f: IO[bytes], ref: _ChunkRef) -> Iterator[tuple[int, int, bytes]]:
        try:
            record = self._read_at(f, ref.offset, ref.length)
            if record[0] != Opcode.CHUNK:
                raise _Damage(ref.offset, "chunk index not pointing at a chunk")
            chunk = _parse(ref.offset, "chunk", lambda: Chunk.read(_StrictStream(record[9:])))
            data = _decompress(chunk, ref.offset)
            records = list(_chunk_records(data, ref.offset))
        except _Damage as err:
            raise RecordingError(f"{self._path}: damaged episode file: {err}") from None
        for opcode, rec in records:
            if opcode == Opcode.MESSAGE:
                yield rec

    def _schema_name(self, channel: Channel) -> str:
        schema = self._layout.schemas.get(channel.schema_id)
        return schema.name if schema is not None else ""

    def _decode(self, item: tuple[int, int, int, int, bytes]) -> EpisodeMessage:
        log_time, _, _, channel_id, data = item
        channel = self._layout.channels[channel_id]
        schema = self._layout.schemas.get(channel.schema_id)
        name = schema.name if schema is not None else ""
        if channel.message_encoding != "protobuf":
            return EpisodeMessage(channel.topic, name, log_time, data)
        decoder = self._decoders.get(channel_id)
        if decoder is None:
            decoder = self._decoder_for(channel, schema)
            self._decoders[channel_id] = decoder
        try:
            msg = decoder(data)
        except DecodeError as err:
            raise RecordingError(
                f"{self._path}: a {name} message on {channel.topic} does not decode: {err}"
            ) from None
        return EpisodeMessage(channel.topic, name, log_time, msg)

    def _decoder_for(self, channel: Channel, schema: Schema | None) -> Callable[[bytes], Any]:
        if schema is None:
            raise RecordingError(f"{self._path}: protobuf channel {channel.topic} has no schema")
        known = _KNOWN_CLASSES.get(schema.name)
        if known is not None:
            return known.FromString
        try:
            decoder = self._factory.decoder_for(channel.message_encoding, schema)
        except Exception as err:  # a damaged or foreign FileDescriptorSet
            raise RecordingError(
                f"{self._path}: schema {schema.name} of {channel.topic} is unusable: {err}"
            ) from None
        if decoder is None:
            raise RecordingError(f"{self._path}: no decoder for schema {schema.name}")
        return decoder

    def _check_version(self) -> None:
        version = self._layout.metadata[topics.META_EPISODE].get("schema_version", "")
        ours = topics.SCHEMA_VERSION.split(".")[0]
        if version and version.split(".")[0] != ours:
            raise RecordingError(
                f"{self._path}: episode schema version {version}, this reader reads {ours}.x"
            )


@dataclass(frozen=True)
class EpisodeSummary:
    """What :func:`read_episode_summary` returns."""

    path: Path
    partial: bool
    problem: str
    episode: dict[str, str]
    result: dict[str, str]
    counts: dict[str, int]  # topic -> messages
    time_range_ns: tuple[int, int]
    file_size: int
    bytes_read: int


def read_episode_summary(path: str | os.PathLike[str]) -> EpisodeSummary:
    """Identity, result and message counts per topic of an episode, without reading chunks
    (complete files: from the summary; partial ones: from the recovery scan)."""
    reader = EpisodeReader(path)
    return EpisodeSummary(
        path=reader.path,
        partial=reader.partial,
        problem=reader.problem,
        episode=reader.episode,
        result=reader.result,
        counts=reader.counts(),
        time_range_ns=reader.time_range_ns(),
        file_size=reader.file_size,
        bytes_read=reader.bytes_read,
    )
