"""The episode writer: topics, schemas, metadata, atomic rename, interruption, chunk layout."""

from __future__ import annotations

from pathlib import Path

import pytest
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.reader import EpisodeReader
from mrg_pipeline.record.synthetic import TWO_LINK_URDF, write_synthetic_episode
from mrg_pipeline.record.writer import EpisodeWriter, metadata_strings, partial_path


@pytest.fixture(scope="module")
def episode(tmp_path_factory: pytest.TempPathFactory):
    """A synthetic episode of every topic: 100 /tf steps, four 640×480 colour + depth frames."""
    return write_synthetic_episode(tmp_path_factory.mktemp("ep") / "synthetic.mcap", steps=100, image_every=25)


def test_every_topic_is_written_and_read_back(episode) -> None:
    assert set(episode.counts) == topics.ALL_TOPICS
    assert episode.counts[topics.CAMERA_COLOR] == 4 and episode.counts[topics.TF] == 101
    reader = EpisodeReader(episode.path)
    assert not reader.partial and reader.problem == ""
    assert reader.counts() == dict(episode.counts)
    assert reader.topics() == dict(topics.SCHEMAS)
    seen: dict[str, int] = {}
    last = -1
    for item in reader.messages():
        assert item.log_time_ns >= last
        last = item.log_time_ns
        assert item.schema == topics.SCHEMAS[item.topic]
        if item.topic != topics.ROBOT_DESCRIPTION:
            assert type(item.message).DESCRIPTOR.full_name == item.schema
        seen[item.topic] = seen.get(item.topic, 0) + 1
    assert seen == dict(episode.counts)
    assert reader.robot_description() == TWO_LINK_URDF


def test_schemas_are_embedded_file_descriptor_sets(episode) -> None:
    """An independent reader (mcap + mcap-protobuf-support) decodes with the embedded schemas."""
    with open(episode.path, "rb") as f:
        mcap = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = mcap.get_summary()
        assert summary is not None
        by_topic = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
        assert by_topic[topics.ROBOT_DESCRIPTION].encoding == "ros2msg"
        assert by_topic[topics.ROBOT_DESCRIPTION].data == b"string data"
        assert all(s.encoding == "protobuf" for t, s in by_topic.items() if t != topics.ROBOT_DESCRIPTION)
        encodings = {c.topic: c.message_encoding for c in summary.channels.values()}
        assert encodings[topics.ROBOT_DESCRIPTION] == "cdr"
        # one schema record per schema name (/gt/mrg and /mrg/graph share mrg.Graph)
        assert len({s.name for s in summary.schemas.values()}) == len(summary.schemas)
        decoded = {
            ch.topic: msg
            for _, ch, _, msg in mcap.iter_decoded_messages(topics=[topics.OUTCOME, topics.CAMERA_COLOR])
        }
    assert decoded[topics.OUTCOME].success is True
    assert decoded[topics.CAMERA_COLOR].format == "jpeg"


def test_metadata_records(episode) -> None:
    meta = EpisodeReader(episode.path).metadata()
    assert set(meta) == {"episode", "result"}
    assert meta["episode"]["schema_version"] == topics.SCHEMA_VERSION
    assert meta["episode"]["episode_id"] == "synthetic-0"
    assert meta["episode"]["seed"] == "0" and "package_version" in meta["episode"]
    assert meta["result"] == {"status": "finished", "success": "true"}


def test_no_partial_left_behind(episode) -> None:
    assert episode.path.exists()
    assert not partial_path(episode.path).exists()
    assert list(episode.path.parent.iterdir()) == [episode.path]


def test_small_topics_never_share_a_chunk_with_images(episode) -> None:
    with open(episode.path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    topic_of = {c.id: c.topic for c in summary.channels.values()}
    kinds = []
    for index in summary.chunk_indexes:
        chunk_topics = {topic_of[c] for c in index.message_index_offsets}
        assert chunk_topics, "every chunk lists its channels"
        has_images = bool(chunk_topics & topics.IMAGE_TOPICS)
        assert not (has_images and chunk_topics & topics.SMALL_TOPICS), chunk_topics
        kinds.append(has_images)
        assert index.compression == "zstd"
        if not has_images:  # small chunks span less than a second of log time
            assert index.message_end_time - index.message_start_time < 1_000_000_000
        assert index.uncompressed_size < 2 * 1024 * 1024
    assert True in kinds and False in kinds


def test_written_as_partial_then_renamed(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    writer = EpisodeWriter(path, {"episode_id": "x"})
    writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="scene", status="ok"), 0)
    assert writer.partial_path == tmp_path / "ep.mcap.partial"
    assert writer.partial_path.exists() and not path.exists()
    assert writer.close() == path
    assert path.exists() and not writer.partial_path.exists()
    with pytest.raises(RecordingError):
        writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(), 1)


def test_keyboard_interrupt_leaves_a_complete_file_marked_interrupted(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    with pytest.raises(KeyboardInterrupt):
        with EpisodeWriter(path, {"episode_id": "x"}) as writer:
            for i in range(10):
                writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="execute", status="ok"), i)
            raise KeyboardInterrupt
    assert path.exists() and not partial_path(path).exists()
    reader = EpisodeReader(path)
    assert not reader.partial
    assert reader.result["status"] == "interrupted"
    assert reader.counts() == {topics.STAGE: 10}


def test_exception_leaves_a_complete_file_marked_failed(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    with pytest.raises(ValueError):
        with EpisodeWriter(path, {"episode_id": "x"}) as writer:
            writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="mrg"), 0)
            raise ValueError("model exploded")
    result = EpisodeReader(path).result
    assert result == {"status": "failed", "error": "ValueError: model exploded"}


def test_an_interrupt_reported_as_another_exception_is_marked_interrupted(tmp_path: Path) -> None:
    # a C extension that caught the Ctrl-C raises TypeError instead (mrg_pipeline.interrupts)
    from swallowed_ctrl_c import swallow_a_ctrl_c

    from mrg_pipeline import interrupts

    path = tmp_path / "ep.mcap"
    with pytest.raises(TypeError):
        with interrupts.recorded(), EpisodeWriter(path, {"episode_id": "x"}) as writer:
            writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="capture"), 0)
            swallow_a_ctrl_c()
    assert EpisodeReader(path).result["status"] == "interrupted"


def test_leaving_the_block_closes_as_finished(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    with EpisodeWriter(path, {"episode_id": "x"}) as writer:
        writer.write_metadata("checkpoints", {"arnet": "sha256:1"})
    meta = EpisodeReader(path).metadata()
    assert meta["result"]["status"] == "finished"
    assert meta["checkpoints"] == {"arnet": "sha256:1"}


def test_abort_removes_the_partial(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    with EpisodeWriter(path, {"episode_id": "x"}) as writer:
        writer.abort()
    assert list(tmp_path.iterdir()) == []


def test_bad_input_is_a_recording_error(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match=r"\.mcap"):
        EpisodeWriter(tmp_path / "ep.bag", {})
    with EpisodeWriter(tmp_path / "ep.mcap", {}) as writer:
        with pytest.raises(RecordingError, match="foxglove.FrameTransforms"):
            writer.write_proto(topics.TF, mrg_pb2.StageEvent(), 0)
        with pytest.raises(RecordingError, match="writer itself"):
            writer.write_metadata("result", {})
        writer.write_proto("/extra", CompressedImage(), 0)
        with pytest.raises(RecordingError, match="carries foxglove.CompressedImage"):
            writer.write_proto("/extra", mrg_pb2.StageEvent(), 0)
        with pytest.raises(RecordingError, match="negative"):
            writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(), -5)
        writer.write_robot_description("<robot/>", 0)


def test_metadata_values_become_strings() -> None:
    assert metadata_strings({"a": "x", "b": True, "c": 3, "d": 0.5, "e": {"k": 1}, "f": None}) == {
        "a": "x", "b": "true", "c": "3", "d": "0.5", "e": '{"k": 1}', "f": "",
    }


def test_interrupt_inside_a_write_keeps_the_partial(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C landing inside a write may leave a torn record: the file stays .partial, recoverable."""
    path = tmp_path / "ep.mcap"
    with pytest.raises(KeyboardInterrupt):
        with EpisodeWriter(path, {"episode_id": "x"}) as writer:
            for i in range(5):
                writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="scene"), i)
            writer.write_metadata("checkpoints", {"a": "1"})

            def torn(*args, **kwargs):
                raise KeyboardInterrupt

            monkeypatch.setattr(writer._mcap, "add_message", torn)  # noqa: SLF001
            writer.write_proto(topics.STAGE, mrg_pb2.StageEvent(stage="scene"), 2_000_000_000)
    assert not path.exists() and partial_path(path).exists()
    reader = EpisodeReader(partial_path(path))
    assert reader.partial and reader.result == {}
    assert reader.metadata()["checkpoints"] == {"a": "1"}
