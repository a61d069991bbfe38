"""Finding episode files and reading each into a compact, frozen per-episode record.

Input: directories (searched recursively; hidden files skipped), glob patterns (``**``
allowed) and files, in any mix; each file is read once.

Per file only the scoring topics (:data:`~mrg_pipeline.record.topics.SCORING_TOPICS`) are read,
through the file's chunk index (the image chunks are never touched), and turned into an
:class:`EpisodeRecord` (the GT and predicted graphs, the task, the outcome with its
measurements) or a :class:`Skipped` (why the file is left out of every rate). Files are read in
parallel worker processes (``jobs``); a record is small and picklable.

What is left out, and the kind it is counted under (:data:`SKIP_KINDS`):

* ``missing`` — a path or pattern that names no file;
* ``not MCAP`` — no MCAP magic bytes;
* ``foreign MCAP`` — an MCAP file without the ``episode`` metadata record (another tool's);
* ``partial`` — cut short, still ``.partial``, or without a ``result`` record (the reader's
  recovery says what was wrong);
* ``unreadable`` — a complete file with damaged chunks, undecodable messages or
  inconsistent content (an edge to a missing node, an unknown relation id, a missing topic);
* ``run not finished`` — a whole file whose ``result`` says the run failed or was interrupted.

Episodes whose method is not implemented yet (the MRG stages recorded as ``not available``,
no ``/mrg/graph``, no ``/outcome``) are read and kept as records with status
:data:`NOT_AVAILABLE`: reported as *not scored*, never as failures, never silently.
"""

from __future__ import annotations

import glob
import os
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import yaml

from mrg_pipeline.errors import MrgError, RecordingError
from mrg_pipeline.record import topics
from mrg_pipeline.record.proto import mrg_pb2
from mrg_pipeline.types import Box, Graph, GraphEdge, GraphNode, Relation, TaskRequest, Triplet

MCAP_MAGIC = b"\x89MCAP0\r\n"

SCORED = "scored"
NOT_AVAILABLE = "not available"

MISSING = "missing"
NOT_MCAP = "not MCAP"
FOREIGN = "foreign MCAP"
PARTIAL = "partial"
UNREADABLE = "unreadable"
NOT_FINISHED = "run not finished"
#: Every kind of skipped file, in report order.
SKIP_KINDS: tuple[str, ...] = (MISSING, NOT_MCAP, FOREIGN, PARTIAL, UNREADABLE, NOT_FINISHED)
#: The ``machine`` of an episode recorded before episodes named their machine.
UNRECORDED = "unrecorded"
#: The ``jitter`` of an episode whose scene was run as written (no placement jitter).
NO_JITTER = "none"
#: The kinds ``--strict`` turns into a non-zero exit.
STRICT_KINDS: frozenset[str] = frozenset(SKIP_KINDS)


class NoEpisodesError(MrgError):
    """Nothing given could be read as an episode."""


class _Inconsistent(Exception):
    """A decoded episode whose content cannot be scored (the reason is the message)."""


@dataclass(frozen=True)
class OutcomeRecord:
    """``/outcome``: the recorded decisions and the predicate's raw measurements."""

    recognised: bool
    success: bool
    relation: int
    measurements: tuple[tuple[str, float], ...]
    thresholds: tuple[tuple[str, float], ...]
    failure_reason: str

    def measurement_map(self) -> dict[str, float]:
        return dict(self.measurements)


@dataclass(frozen=True)
class EpisodeRecord:
    """What scoring needs of one readable episode (a few kB, picklable)."""

    path: str
    file_size: int
    bytes_read: int
    episode_id: str
    scene: str
    split: str
    method: str
    relation: str  # the task relation's name
    status: str  # SCORED or NOT_AVAILABLE
    point_choice: str = "centroid"  # the affordance stage's grasp point (older files: the only one then)
    machine: str = UNRECORDED  # the machine that ran it (episode.machine(); older files did not record it)
    jitter: str = NO_JITTER  # the placement jitter's seed, from the recorded scene spec
    note: str = ""  # why not scored (the stage's message)
    gt: Graph | None = None
    graph: Graph | None = None  # the method's MRG, every edge before the threshold
    task: TaskRequest | None = None
    task_iou: float = 0.5  # the IoU threshold recognition was decided with
    outcome: OutcomeRecord | None = None


@dataclass(frozen=True)
class Skipped:
    """A file (or a path naming none) left out of the rates, and why."""

    path: str
    kind: str
    reason: str
    file_size: int = 0
    bytes_read: int = 0
    split: str = ""  # from the file's ``episode`` record, when it could be read
    method: str = ""
    scene: str = ""


Item = EpisodeRecord | Skipped


# ---------------------------------------------------------------------------------------------
# finding files


def _has_magic(text: str) -> bool:
    return glob.has_magic(text)


def _files_under(folder: Path) -> list[Path]:
    out = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        out.extend(Path(root) / f for f in sorted(files) if not f.startswith("."))
    return out


def find_episode_files(paths: Sequence[str | os.PathLike[str]]) -> tuple[list[Path], list[Skipped]]:
    """The files named by ``paths`` (directories, globs, files), each once, in the order
    given; plus a :data:`MISSING` entry for each path that names nothing."""
    found: list[Path] = []
    missing: list[Skipped] = []
    seen: set[Path] = set()

    def add(p: Path) -> None:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            found.append(p)

    for raw in paths:
        text = os.fspath(raw)
        p = Path(text)
        if p.is_dir():
            for f in _files_under(p):
                add(f)
        elif p.exists():
            add(p)
        elif _has_magic(text):
            matches = sorted(glob.glob(text, recursive=True))
            if not matches:
                missing.append(Skipped(text, MISSING, "no file matches this pattern"))
            for m in matches:
                mp = Path(m)
                for f in _files_under(mp) if mp.is_dir() else [mp]:
                    add(f)
        else:
            missing.append(Skipped(text, MISSING, "no such file or directory"))
    return found, missing


# ---------------------------------------------------------------------------------------------
# reading one file


def _box(msg: mrg_pb2.Box) -> Box:
    return Box(msg.x0, msg.y0, msg.x1, msg.y1)


def _relation(value: int, where: str) -> Relation:
    try:
        return Relation(value)
    except ValueError:
        raise _Inconsistent(f"{where} has an unknown relation id {value}") from None


def graph_from_msg(msg: mrg_pb2.Graph, where: str) -> Graph:
    """A recorded ``mrg.Graph`` as a :class:`~mrg_pipeline.types.Graph` (validated)."""
    nodes = tuple(GraphNode(_box(n.box), n.score, n.object_index) for n in msg.nodes)
    edges = []
    for k, e in enumerate(msg.edges):
        if not (0 <= e.subject < len(nodes) and 0 <= e.object < len(nodes)):
            raise _Inconsistent(f"{where} edge {k} points at a node that does not exist")
        edges.append(GraphEdge(e.subject, e.object, _relation(e.relation, f"{where} edge {k}"), e.score, e.rank))
    return Graph(nodes, tuple(edges), method=msg.method, checkpoint=msg.checkpoint, threshold=msg.threshold)


def task_from_msg(msg: mrg_pb2.Task) -> TaskRequest:
    """A recorded ``mrg.Task`` as the :class:`~mrg_pipeline.types.TaskRequest` pointed at."""
    triplet = Triplet(msg.subject, _relation(msg.relation, "/task"), msg.object)
    return TaskRequest(triplet, _box(msg.subject_box), _box(msg.object_box))


def outcome_from_msg(msg: mrg_pb2.Outcome) -> OutcomeRecord:
    return OutcomeRecord(
        recognised=msg.recognised,
        success=msg.success,
        relation=int(_relation(msg.relation, "/outcome")),
        measurements=tuple(sorted((k, float(v)) for k, v in msg.measurements.items())),
        thresholds=tuple(sorted((k, float(v)) for k, v in msg.thresholds.items())),
        failure_reason=msg.failure_reason,
    )


def _classify_recording_error(err: RecordingError) -> str:
    text = str(err)
    if "not an mrg-pipeline episode" in text:
        return FOREIGN
    if "not an MCAP file" in text:
        return NOT_MCAP
    return UNREADABLE


def _short(err: BaseException, path: str) -> str:
    """The error's message without the leading ``PATH: `` the reader puts in front."""
    text = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
    prefix = f"{path}: "
    return text[len(prefix):] if text.startswith(prefix) else text


def read_episode(path: str | os.PathLike[str]) -> Item:
    """One file as an :class:`EpisodeRecord`, or a :class:`Skipped` saying why not. Never raises
    for anything the file's bytes hold."""
    from mrg_pipeline.record.reader import EpisodeReader  # imported here: workers import lazily

    name = os.fspath(path)
    size = 0
    try:
        size = os.path.getsize(name)
        with open(name, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
    except OSError as err:
        return Skipped(name, MISSING if not os.path.exists(name) else UNREADABLE, f"cannot read: {err.strerror or err}")
    if head != MCAP_MAGIC:
        return Skipped(name, NOT_MCAP, "not an MCAP file (no MCAP magic bytes)", size, len(head))
    reader = None
    try:
        reader = EpisodeReader(name)
        meta = reader.episode
        where = dict(split=meta.get("split", "") or "?", method=meta.get("method", "") or "?",
                     scene=meta.get("scene", "") or "?")
        if reader.partial:
            return Skipped(name, PARTIAL, reader.problem or "partial episode file", size, reader.bytes_read, **where)
        status = reader.result.get("status", "")
        if status != "finished":
            error = reader.result.get("error", "")
            return Skipped(name, NOT_FINISHED, f"the run ended with status {status!r}" + (f": {error}" if error else ""),
                           size, reader.bytes_read, **where)
        return _record(reader, name, size)
    except RecordingError as err:
        return Skipped(name, _classify_recording_error(err), _short(err, name), size,
                       reader.bytes_read if reader is not None else 0)
    except _Inconsistent as err:
        return Skipped(name, UNREADABLE, str(err), size, reader.bytes_read if reader is not None else 0)
    except Exception as err:  # untrusted bytes: whatever a parser throws, the file is unreadable
        return Skipped(name, UNREADABLE, f"unexpected {type(err).__name__} while reading: {_short(err, name)}",
                       size, reader.bytes_read if reader is not None else 0)


def _jitter_seed(spec_yaml: str) -> str:
    """The placement jitter's seed in a recorded scene spec (``none`` when it has none)."""
    if "placement_jitter" not in spec_yaml:  # the common case, without parsing
        return NO_JITTER
    try:
        data = yaml.safe_load(spec_yaml)
        seed = int(data["placement_jitter"]["seed"])
    except (yaml.YAMLError, TypeError, KeyError, ValueError) as err:
        raise _Inconsistent(f"its recorded scene spec's placement_jitter cannot be read ({type(err).__name__})") from None
    return str(seed) if seed > 0 else NO_JITTER


def _record(reader: Any, name: str, size: int) -> EpisodeRecord:
    latest: dict[str, Any] = {}
    stages: dict[str, mrg_pb2.StageEvent] = {}
    scene_split, jitter = "", NO_JITTER
    for item in reader.messages(topics.SCORING_TOPICS):
        if item.topic == topics.STAGE:
            stages[item.message.stage] = item.message
        elif item.topic == topics.SCENE:
            scene_split, jitter = item.message.split, _jitter_seed(item.message.spec_yaml)
        else:
            latest[item.topic] = item.message
    meta = reader.episode
    task_msg = latest.get(topics.TASK)
    task = task_from_msg(task_msg) if task_msg is not None else None
    common = dict(
        path=name,
        file_size=size,
        bytes_read=reader.bytes_read,
        episode_id=meta.get("episode_id", "") or Path(name).stem,
        scene=meta.get("scene", "") or "?",
        split=meta.get("split", "") or scene_split or "?",
        method=meta.get("method", "") or "?",
        relation=task.triplet.relation.label if task is not None else "?",
        point_choice=meta.get("point_choice", "") or "centroid",
        machine=meta.get("machine", "") or UNRECORDED,
        jitter=jitter,
    )
    graph_msg = latest.get(topics.MRG_GRAPH)
    outcome_msg = latest.get(topics.OUTCOME)
    mrg_stage = stages.get("mrg")
    unavailable = [ev for ev in stages.values() if ev.status == NOT_AVAILABLE]
    if outcome_msg is None and unavailable:
        first = mrg_stage if mrg_stage is not None and mrg_stage.status == NOT_AVAILABLE else unavailable[0]
        note = first.message or f"stage {first.stage} not available"
        return EpisodeRecord(status=NOT_AVAILABLE, note=note, **common)
    missing = [t for t, m in ((topics.GT_MRG, latest.get(topics.GT_MRG)), (topics.MRG_GRAPH, graph_msg),
                              (topics.TASK, task_msg), (topics.OUTCOME, outcome_msg)) if m is None]
    if missing:
        raise _Inconsistent(f"a finished episode without {', '.join(missing)}")
    graph = graph_from_msg(graph_msg, topics.MRG_GRAPH)
    variant = graph_msg.variant
    if variant:
        common["method"] = f"{common['method']}-{variant}"
    return EpisodeRecord(
        status=SCORED,
        gt=graph_from_msg(latest[topics.GT_MRG], topics.GT_MRG),
        graph=graph,
        task=task,
        task_iou=task_msg.iou_threshold or 0.5,
        outcome=outcome_from_msg(outcome_msg),
        **common,
    )


# ---------------------------------------------------------------------------------------------
# reading many


def default_jobs() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _read_batch(paths: Sequence[str]) -> list[Item]:
    return [read_episode(p) for p in paths]


def read_archive(files: Iterable[str | os.PathLike[str]], jobs: int = 1) -> list[Item]:
    """Read every file (in ``jobs`` worker processes when > 1), results in the input order.

    A worker that dies (it should not: every parse is guarded) marks its batch unreadable.
    """
    names = [os.fspath(f) for f in files]
    if jobs <= 1 or len(names) < 8:
        return _read_batch(names)
    size = max(1, min(64, len(names) // (jobs * 4)))
    batches = [names[i:i + size] for i in range(0, len(names), size)]
    out: list[Item] = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures: list[Future[list[Item]]] = [pool.submit(_read_batch, b) for b in batches]
        for batch, fut in zip(batches, futures):
            try:
                out.extend(fut.result())
            except BrokenProcessPool:
                out.extend(Skipped(p, UNREADABLE, "the reading process died on this batch of files") for p in batch)
    return out


def load(paths: Sequence[str | os.PathLike[str]], jobs: int = 1) -> list[Item]:
    """Find and read: every path's files as records or skips (missing paths included)."""
    files, missing = find_episode_files(paths)
    return list(missing) + read_archive(files, jobs)
