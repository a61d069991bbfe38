"""The episode reader: indexed reads, recovery of cut-short and damaged files, bad input."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from mcap_protobuf.writer import Writer as ProtobufWriter

from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.reader import EpisodeReader, read_episode_summary
from mrg_pipeline.record.synthetic import write_synthetic_episode
from mrg_pipeline.record.writer import EpisodeWriter

_FUZZ = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def small_episode(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_synthetic_episode(tmp_path_factory.mktemp("small") / "ep.mcap", steps=60, image_every=20).path


@pytest.fixture(scope="module")
def long_episode(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """10 s at 50 Hz with colour + depth at 2 Hz: the shape of a real episode."""
    return write_synthetic_episode(tmp_path_factory.mktemp("long") / "ep.mcap", steps=500, image_every=25).path


def _messages_in_whole_chunks(path: Path, cut: int) -> dict[str, int]:
    """Per topic, the messages of the chunks that end at or before ``cut`` (independent reader)."""
    counts: dict[str, int] = {}
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None
        for index in summary.chunk_indexes:
            if index.chunk_start_offset + index.chunk_length > cut:
                continue
            f.seek(index.chunk_start_offset + 9)
            from mcap.data_stream import ReadDataStream

            for record in breakup_chunk(Chunk.read(ReadDataStream(f))):
                if isinstance(record, Message):
                    topic = summary.channels[record.channel_id].topic
                    counts[topic] = counts.get(topic, 0) + 1
    return counts


def _read_all(path: Path) -> tuple[EpisodeReader, int]:
    reader = EpisodeReader(path)
    return reader, sum(1 for _ in reader.messages())


def test_truncated_at_half_recovers_the_whole_chunks(long_episode: Path, tmp_path: Path) -> None:
    data = long_episode.read_bytes()
    cut = len(data) // 2
    cut_path = tmp_path / "cut.mcap"
    cut_path.write_bytes(data[:cut])
    expected = _messages_in_whole_chunks(long_episode, cut)
    assert sum(expected.values()) > 0

    reader = EpisodeReader(cut_path)
    assert reader.partial
    assert "summary" in reader.problem and "cut" in reader.problem
    assert reader.counts() == expected
    got: dict[str, int] = {}
    last = -1
    for item in reader.messages():
        assert item.log_time_ns >= last
        last = item.log_time_ns
        got[item.topic] = got.get(item.topic, 0) + 1
    assert got == expected
    assert reader.episode["episode_id"] == "synthetic-0"
    assert reader.result == {}
    small = sum(1 for _ in reader.messages(topics.SMALL_TOPICS))
    assert small == sum(n for t, n in expected.items() if t in topics.SMALL_TOPICS)
    summary = read_episode_summary(cut_path)
    assert summary.partial and summary.counts == expected


def test_a_complete_file_named_partial_is_partial(small_episode: Path, tmp_path: Path) -> None:
    copy = tmp_path / "ep.mcap.partial"
    shutil.copy(small_episode, copy)
    reader = EpisodeReader(copy)
    assert reader.partial and ".partial" in reader.problem
    assert reader.counts() == EpisodeReader(small_episode).counts()


@_FUZZ
@given(fraction=st.floats(min_value=0.0, max_value=1.0))
def test_any_cut_gives_partial_or_error(small_episode: Path, tmp_path: Path, fraction: float) -> None:
    data = small_episode.read_bytes()
    cut = int(len(data) * fraction)
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[:cut])
    try:
        reader, n = _read_all(path)
    except RecordingError as err:
        assert "\n" not in str(err)
        return
    assert reader.partial or cut == len(data)
    assert n == sum(_messages_in_whole_chunks(small_episode, cut).values())


@_FUZZ
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 7)), min_size=1, max_size=8))
def test_bit_flips_give_partial_error_or_a_read(small_episode: Path, tmp_path: Path, flips) -> None:
    data = bytearray(small_episode.read_bytes())
    for where, bit in flips:
        data[int(where * len(data))] ^= 1 << bit
    path = tmp_path / "flipped.mcap"
    path.write_bytes(bytes(data))
    try:
        _read_all(path)
    except RecordingError as err:
        assert "\n" not in str(err)


@_FUZZ
@given(blob=st.binary(max_size=4096), with_magic=st.booleans())
def test_random_bytes_are_a_recording_error(tmp_path: Path, blob: bytes, with_magic: bool) -> None:
    path = tmp_path / "random.mcap"
    path.write_bytes((b"\x89MCAP0\r\n" if with_magic else b"") + blob)
    with pytest.raises(RecordingError):
        _read_all(path)


def test_summary_damage_falls_back_to_a_scan(small_episode: Path, tmp_path: Path) -> None:
    data = bytearray(small_episode.read_bytes())
    data[-100] ^= 0xFF  # inside the summary section: its CRC fails
    path = tmp_path / "damaged.mcap"
    path.write_bytes(bytes(data))
    reader, n = _read_all(path)
    assert reader.partial and "summary" in reader.problem
    assert n == sum(EpisodeReader(small_episode).counts().values())


def test_reading_small_topics_skips_the_images(long_episode: Path) -> None:
    reader = EpisodeReader(long_episode)
    opened = reader.bytes_read
    n = sum(1 for _ in reader.messages(topics.SMALL_TOPICS))
    counts = reader.counts()
    assert n == sum(v for t, v in counts.items() if t in topics.SMALL_TOPICS)
    assert reader.bytes_read < reader.file_size / 10, (opened, reader.bytes_read, reader.file_size)
    scoring = EpisodeReader(long_episode)
    assert sum(1 for _ in scoring.messages(topics.SCORING_TOPICS)) == sum(
        v for t, v in counts.items() if t in topics.SCORING_TOPICS
    )
    assert scoring.bytes_read < reader.bytes_read


def test_summary_reads_no_chunks(long_episode: Path) -> None:
    summary = read_episode_summary(long_episode)
    assert not summary.partial
    assert summary.counts[topics.CAMERA_DEPTH] == 20 and summary.counts[topics.TF] == 501
    assert summary.result["status"] == "finished"
    assert summary.bytes_read < 100_000 < summary.file_size


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="no such episode file"):
        EpisodeReader(tmp_path / "nope.mcap")
    with pytest.raises(RecordingError, match="not a file"):
        EpisodeReader(tmp_path)


def test_not_mcap(tmp_path: Path) -> None:
    path = tmp_path / "notes.mcap"
    path.write_text("just some text\n")
    with pytest.raises(RecordingError, match="not an MCAP file"):
        EpisodeReader(path)


def test_mcap_of_another_tool(tmp_path: Path) -> None:
    path = tmp_path / "other.mcap"
    with open(path, "wb") as f:
        writer = ProtobufWriter(f)
        writer.write_message("/stage", mrg_pb2.StageEvent(stage="x"), log_time=0, publish_time=0)
        writer.finish()
    with pytest.raises(RecordingError, match="not an mrg-pipeline episode"):
        EpisodeReader(path)


def test_newer_schema_major_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "future.mcap"
    with EpisodeWriter(path, {"schema_version": "99.0"}):
        pass
    with pytest.raises(RecordingError, match="schema version 99.0"):
        EpisodeReader(path)


def test_damaged_chunk_of_a_complete_file_is_one_clear_error(small_episode: Path, tmp_path: Path) -> None:
    with open(small_episode, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    first = min(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    data = bytearray(small_episode.read_bytes())
    data[first.chunk_start_offset + first.chunk_length // 2] ^= 0x55
    path = tmp_path / "bad_chunk.mcap"
    path.write_bytes(bytes(data))
    reader = EpisodeReader(path)
    with pytest.raises(RecordingError, match="damaged episode file"):
        list(reader.messages())
