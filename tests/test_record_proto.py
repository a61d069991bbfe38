"""The committed mrg_pb2 is generated from mrg.proto and imports with the installed runtime."""

from __future__ import annotations

import re
from pathlib import Path

import google.protobuf
import pytest

from mrg_pipeline.record.proto import build, mrg_pb2

pytest.importorskip("grpc_tools")


def _normalised(data: bytes) -> bytes:
    """Generated code with the protoc-version lines blanked (so a newer grpcio-tools still passes)."""
    text = re.sub(rb"# Protobuf Python Version: [^\n]*", b"# Protobuf Python Version: X", data)
    return re.sub(rb"_runtime_version\.ValidateProtobufRuntimeVersion\([^)]*\)", b"VALIDATE()", text)


def test_committed_code_is_up_to_date(tmp_path: Path) -> None:
    generated = build.generate(tmp_path)
    for path in generated:
        committed = build.PROTO_DIR / path.name
        assert committed.exists(), f"{committed.name} missing: run python -m mrg_pipeline.record.proto.build"
        assert _normalised(committed.read_bytes()) == _normalised(path.read_bytes()), (
            f"{committed.name} is stale: run python -m mrg_pipeline.record.proto.build"
        )


def test_generated_code_matches_runtime_major() -> None:
    header = (build.PROTO_DIR / "mrg_pb2.py").read_text()
    gen = re.search(r"# Protobuf Python Version: (\d+)\.(\d+)\.(\d+)", header)
    assert gen is not None
    runtime = tuple(int(p) for p in google.protobuf.__version__.split(".")[:3])
    assert tuple(int(g) for g in gen.groups()) <= runtime


def test_messages_round_trip() -> None:
    task = mrg_pb2.Task(relation=2, relation_name="pour", subject=0, object=1, recognised=False)
    assert not task.HasField("matched_edge")
    task.matched_edge = 0
    again = mrg_pb2.Task.FromString(task.SerializeToString())
    assert again.HasField("matched_edge") and again.matched_edge == 0
    outcome = mrg_pb2.Outcome(success=True, measurements={"fraction_inside": 0.75})
    assert mrg_pb2.Outcome.FromString(outcome.SerializeToString()).measurements["fraction_inside"] == 0.75


def test_every_topic_schema_exists() -> None:
    from mrg_pipeline.record import topics

    for schema in topics.SCHEMAS.values():
        if schema.startswith("mrg."):
            assert schema.removeprefix("mrg.") in mrg_pb2.DESCRIPTOR.message_types_by_name, schema
    assert mrg_pb2.DESCRIPTOR.package == "mrg"
    assert list(mrg_pb2.DESCRIPTOR.dependencies) == []  # int64 ns times, no Timestamp import
