"""Resume: which jobs already have a complete episode file, so a rerun skips them.

A job's file counts as complete when the reader opens it as a whole file (not partial, a
``result`` record present), its ``result.status`` is ``finished``, and its ``episode`` record
is this job's (scene, method, seed; for a re-run, the same parent and stage). Anything else
(no file, a ``.partial``, an interrupted or failed run, another job's file under this name)
is run again and overwritten.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mrg_pipeline.bench.jobs import Job
from mrg_pipeline.errors import RecordingError
from mrg_pipeline.record.writer import STATUS_FINISHED, partial_path


@dataclass(frozen=True)
class FileState:
    complete: bool
    detail: str  # the outcome of a complete file, or why the job must run


def file_state(job: Job) -> FileState:
    from mrg_pipeline.record.reader import EpisodeReader

    path = Path(job.out)
    if not path.exists():
        left = partial_path(path)
        return FileState(False, f"a partial file {left.name} from an earlier run" if left.exists() else "no file yet")
    try:
        reader = EpisodeReader(path)
    except RecordingError as err:
        return FileState(False, f"unreadable ({err})")
    if reader.partial:
        return FileState(False, f"partial ({reader.problem})")
    result = reader.result
    status = result.get("status", "")
    if status != STATUS_FINISHED:
        return FileState(False, f"its run {status or 'did not finish'}")
    ep = reader.episode
    if ep.get("method") != job.method:
        return FileState(False, f"it holds method {ep.get('method')!r}, not {job.method!r}")
    if job.scene is not None:
        if ep.get("scene") != job.scene.name or ep.get("seed") != str(job.scene.seed):
            return FileState(False, f"it holds scene {ep.get('scene')} seed {ep.get('seed')}, not "
                                    f"{job.scene.name} seed {job.scene.seed}")
    if job.parent:
        if ep.get("parent_path") != job.parent or ep.get("from_stage") != job.from_stage:
            return FileState(False, "it was re-run from another parent episode or stage")
    outcome = result.get("outcome", "") or "finished"
    if outcome == "failure" and result.get("failure_reason"):
        outcome += f": {result['failure_reason']}"
    return FileState(True, outcome)
