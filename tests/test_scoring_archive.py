"""Reading an archive: records of good episodes; every bad file counted apart, never a crash."""

from __future__ import annotations

import os
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import Writer as McapWriter

from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.record.synthetic import write_synthetic_episode
from mrg_pipeline.scoring import archive
from mrg_pipeline.scoring.archive import EpisodeRecord, Skipped, find_episode_files, load, read_archive, read_episode
from mrg_pipeline.scoring.sample_archive import downscale_episode, rewrite_episode
from mrg_pipeline.scoring.tables import score


def not_available(topic, msg):
    """What an episode of an unavailable method records: no graph, no outcome, stages 'not available'."""
    if topic in (topics.MRG_GRAPH, topics.OUTCOME):
        return None
    if topic == topics.STAGE and msg.stage not in ("scene", "capture"):
        return mrg_pb2.StageEvent(stage=msg.stage, status="not available", start_ns=msg.start_ns,
                                  end_ns=msg.end_ns, message="method 'arnet' is not implemented yet")
    return msg


def foreign_mcap(path: Path) -> None:
    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start(profile="", library="someone-else")
        sid = w.register_schema(name="text", encoding="jsonschema", data=b"{}")
        cid = w.register_channel(topic="/chatter", message_encoding="json", schema_id=sid)
        w.add_message(channel_id=cid, log_time=1, data=b'{"a": 1}', publish_time=1)
        w.finish()


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    return write_synthetic_episode(tmp_path_factory.mktemp("base") / "base.mcap", steps=10, image_every=100).path


@pytest.fixture(scope="module")
def arch(base, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("archive")
    keep = lambda topic, msg: msg  # noqa: E731
    for method, split in [("oracle", "seen"), ("oracle", "intra"), ("dkg", "seen"), ("dkg", "inter")]:
        rewrite_episode(base, root / split / f"{method}_{split}.mcap", keep, info={"method": method, "split": split})
    rewrite_episode(base, root / "seen" / "arnet_seen.mcap", not_available, info={"method": "arnet", "split": "seen"},
                    result={"outcome": "not available"})
    data = (root / "seen" / "oracle_seen.mcap").read_bytes()
    (root / "bad").mkdir()
    (root / "bad" / "truncated.mcap").write_bytes(data[: len(data) // 3])
    (root / "bad" / "random.mcap").write_bytes(random.Random(1).randbytes(5000))
    (root / "bad" / "notes.txt").write_text("not an episode\n")
    foreign_mcap(root / "bad" / "foreign.mcap")
    (root / "bad" / "cut.mcap.partial").write_bytes(data[: len(data) - 100])
    rewrite_episode(base, root / "bad" / "failed.mcap", keep, result={"status": "failed", "error": "RuntimeError: boom"})
    (root / ".hidden.mcap").write_bytes(b"ignored")
    return root


def by_name(items):
    return {Path(i.path).name: i for i in items}


def test_every_file_is_a_record_or_a_reasoned_skip(arch):
    items = by_name(load([arch], jobs=1))
    assert ".hidden.mcap" not in items
    good = {n: i for n, i in items.items() if isinstance(i, EpisodeRecord)}
    assert set(good) == {"oracle_seen.mcap", "oracle_intra.mcap", "dkg_seen.mcap", "dkg_inter.mcap", "arnet_seen.mcap"}
    assert good["dkg_inter.mcap"].split == "inter" and good["dkg_inter.mcap"].method == "dkg"
    assert good["oracle_seen.mcap"].status == archive.SCORED and good["oracle_seen.mcap"].relation == "pour"
    assert good["arnet_seen.mcap"].status == archive.NOT_AVAILABLE
    assert "not implemented" in good["arnet_seen.mcap"].note
    kinds = {n: i.kind for n, i in items.items() if isinstance(i, Skipped)}
    assert kinds == {
        "truncated.mcap": archive.PARTIAL,
        "random.mcap": archive.NOT_MCAP,
        "notes.txt": archive.NOT_MCAP,
        "foreign.mcap": archive.FOREIGN,
        "cut.mcap.partial": archive.PARTIAL,
        "failed.mcap": archive.NOT_FINISHED,
    }
    # (the synthetic episode's metadata says method arnet, split seen)
    assert "boom" in items["failed.mcap"].reason and items["failed.mcap"].method == "arnet"
    assert all(i.reason for i in items.values() if isinstance(i, Skipped))


def test_bad_files_are_left_out_of_the_rates_and_counted(arch):
    report = score(load([arch], jobs=1))
    f = report.files
    assert f["files"] == 11 and f["scored"] == 4 and f[archive.NOT_AVAILABLE] == 1
    assert (f[archive.PARTIAL], f[archive.NOT_MCAP], f[archive.FOREIGN], f[archive.NOT_FINISHED]) == (2, 2, 1, 1)
    assert report.total.trr.n == 4 and report.total.tc.n == 4
    seen_arnet = [c for c in report.cells if dict(c.keys) == {"split": "seen", "method": "arnet"}]
    # the failed run names arnet/seen in its metadata: an error in that cell, beside the not-scored episode
    assert seen_arnet[0].episodes == 0 and seen_arnet[0].not_scored == 1 and seen_arnet[0].errors == 1


def test_parallel_reading_gives_the_same_records(arch):
    files, _ = find_episode_files([arch])
    assert read_archive(files, jobs=2) == read_archive(files, jobs=1)


def test_only_the_small_topics_are_read(arch, base, tmp_path):
    big = write_synthetic_episode(tmp_path / "big.mcap", steps=100, image_every=5).path
    rec = read_episode(big)
    assert isinstance(rec, EpisodeRecord)
    assert rec.bytes_read < 0.25 * rec.file_size


def test_find_files_from_dirs_globs_and_files(arch):
    files, missing = find_episode_files([arch / "seen", str(arch / "*" / "dkg_*.mcap"), arch / "intra" / "oracle_intra.mcap",
                                         arch / "seen" / "arnet_seen.mcap", arch / "nope.mcap", str(arch / "zz*")])
    names = [p.name for p in files]
    assert names == ["arnet_seen.mcap", "dkg_seen.mcap", "oracle_seen.mcap", "dkg_inter.mcap", "oracle_intra.mcap"]
    assert [(Path(m.path).name, m.kind) for m in missing] == [("nope.mcap", archive.MISSING), ("zz*", archive.MISSING)]
    assert any("pattern" in m.reason for m in missing)


def test_downscaled_copy_scores_the_same(base, tmp_path):
    small = downscale_episode(base, tmp_path / "small.mcap")
    assert small.images == 2 and small.size < small.source_size
    a, b = read_episode(base), read_episode(small.path)
    assert (a.gt, a.graph, a.task, a.outcome) == (b.gt, b.graph, b.task, b.outcome)


# -- fuzzing: random, truncated and bit-flipped files never crash the scorer -----------------


@pytest.fixture(scope="module")
def good_bytes(base) -> bytes:
    return base.read_bytes()


def _check(path: Path) -> None:
    item = read_episode(path)
    assert isinstance(item, (EpisodeRecord, Skipped))
    if isinstance(item, Skipped):
        assert item.reason and item.kind in archive.SKIP_KINDS
    score([item])  # scoring what was read never raises either


FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(data=st.binary(max_size=4096), magic=st.booleans())
def test_fuzz_random_bytes(tmp_path, data, magic):
    p = tmp_path / "fuzz.mcap"
    p.write_bytes((archive.MCAP_MAGIC if magic else b"") + data)
    _check(p)


@FUZZ
@given(cut=st.integers(min_value=0, max_value=10**9))
def test_fuzz_truncated(tmp_path, good_bytes, cut):
    p = tmp_path / "cut.mcap"
    p.write_bytes(good_bytes[: cut % (len(good_bytes) + 1)])
    _check(p)


@FUZZ
@given(flips=st.lists(st.tuples(st.integers(min_value=0, max_value=10**9), st.integers(0, 7)), min_size=1, max_size=8),
       tail=st.booleans())
def test_fuzz_bit_flips(tmp_path, good_bytes, flips, tail):
    data = bytearray(good_bytes)
    for pos, bit in flips:
        # half the examples aim at the summary and footer (the last 4 kB), where the index lives
        span = min(4096, len(data)) if tail else len(data)
        data[len(data) - span + pos % span] ^= 1 << bit
    p = tmp_path / "flip.mcap"
    p.write_bytes(bytes(data))
    _check(p)


def test_fuzz_bit_flips_in_the_small_chunks_are_reported(tmp_path, good_bytes):
    """Deterministic sweep: a flipped byte every 997 bytes, one file each; nothing raises."""
    for pos in range(8, len(good_bytes), 997):
        data = bytearray(good_bytes)
        data[pos] ^= 0x5A
        p = tmp_path / f"flip{pos}.mcap"
        p.write_bytes(bytes(data))
        _check(p)
        os.unlink(p)


def test_unreadable_file_is_skipped_not_raised(tmp_path):
    d = tmp_path / "locked"
    d.mkdir()
    assert isinstance(read_episode(d), Skipped)  # a directory given as a file
    assert read_episode(tmp_path / "none.mcap").kind == archive.MISSING


def test_the_jitter_seed_is_read_from_the_recorded_scene_spec():
    from mrg_pipeline.scoring.archive import _Inconsistent, _jitter_seed

    assert _jitter_seed("name: a\nobjects: [cup]\n") == "none"
    assert _jitter_seed("name: a\nplacement_jitter: {seed: 3, radius_um: 1.0}\n") == "3"
    assert _jitter_seed("name: a\nplacement_jitter: {seed: 0}\n") == "none"
    with pytest.raises(_Inconsistent, match="placement_jitter"):
        _jitter_seed("name: a\nplacement_jitter: 7\n")
