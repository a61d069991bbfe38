"""Re-deciding an episode's recognition and success offline, from what it recorded.

**Recognition** (with ``mrg_threshold`` τ′ and/or ``iou`` t′ given): the recorded MRG
(``/mrg/graph``: every edge after triplet NMS, before the threshold) and the boxes pointed at
(``/task``) go through the very rule of the online stage,
:func:`mrg_pipeline.stages.recognition.recognise`, with the graph's threshold replaced by τ′
and the IoU threshold by t′ (each as recorded when not given).

**Success** (with ``criteria`` given): ``Criteria.decide(relation, measurements)`` on the
predicate's recorded raw measurements (``/outcome``), the same decision the outcome stage
made online with the thresholds of its time.

What cannot be known offline is not invented:

* an episode that is *not recognised* under the new settings is not successful;
* an episode that ended before execution (not recognised online, unreachable, no affordance
  points) has no measurements, so its success stays as recorded (not successful); in
  particular one that *becomes* recognised under the new settings was never executed and is
  counted not successful (``never_executed``: its TC is a lower bound), and one whose new
  matched edge differs from the recorded one still carries the recorded execution.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Iterable

from mrg_pipeline.outcome.criteria import Criteria
from mrg_pipeline.scoring.archive import EpisodeRecord
from mrg_pipeline.stages.recognition import recognise
from mrg_pipeline.types import Relation


@dataclass(frozen=True)
class Settings:
    """What to re-decide with; ``None`` keeps the recorded decision."""

    mrg_threshold: float | None = None
    iou: float | None = None
    criteria: Criteria | None = None

    @property
    def redecides_recognition(self) -> bool:
        return self.mrg_threshold is not None or self.iou is not None

    def describe(self) -> list[str]:
        """One phrase per re-decided result (empty: everything as recorded)."""
        out = []
        if self.redecides_recognition:
            parts = []
            if self.mrg_threshold is not None:
                parts.append(f"MRG threshold {self.mrg_threshold:g}")
            if self.iou is not None:
                parts.append(f"IoU {self.iou:g}")
            out.append("recognition re-decided from the recorded edges (" + ", ".join(parts) + ")")
        if self.criteria is not None:
            out.append(f"success re-decided from the recorded measurements ({self.criteria.source})")
        return out


@dataclass(frozen=True)
class Decision:
    """An episode's recognition and success under some :class:`Settings`."""

    recognised: bool
    success: bool
    recognition_redecided: bool = False
    success_redecided: bool = False
    recognition_changed: bool = False
    success_changed: bool = False
    never_executed: bool = False  # recognised now, not online: no execution to judge


def recognised_again(record: EpisodeRecord, mrg_threshold: float | None, iou: float | None) -> bool:
    """Recognition of ``record`` by the online rule under τ′ = ``mrg_threshold``, t′ = ``iou``."""
    if record.graph is None or record.task is None:
        raise ValueError(f"{record.path}: no recorded graph or task to re-decide recognition from")
    graph = record.graph
    if mrg_threshold is not None:
        graph = dataclasses.replace(graph, threshold=mrg_threshold)
    return recognise(graph, record.task, iou if iou is not None else record.task_iou).recognised


def decide(record: EpisodeRecord, settings: Settings = Settings()) -> Decision:
    """Recognition and success of a scored ``record`` under ``settings`` (see the module doc)."""
    outcome = record.outcome
    if outcome is None:
        raise ValueError(f"{record.path}: no recorded outcome")
    recognised = outcome.recognised
    rec_redecided = settings.redecides_recognition
    if rec_redecided:
        recognised = recognised_again(record, settings.mrg_threshold, settings.iou)
    success = outcome.success
    succ_redecided = False
    never_executed = False
    if not recognised:
        success = False
    elif not outcome.recognised:
        success, never_executed = False, True
    elif settings.criteria is not None and outcome.measurements:
        success, _ = settings.criteria.decide(Relation(outcome.relation), outcome.measurement_map())
        succ_redecided = True
    return Decision(
        recognised=recognised,
        success=success,
        recognition_redecided=rec_redecided,
        success_redecided=succ_redecided,
        recognition_changed=recognised != outcome.recognised,
        success_changed=success != outcome.success,
        never_executed=never_executed,
    )


@dataclass(frozen=True)
class RedecideSummary:
    """How many results were re-decided and how many changed."""

    episodes: int
    recognition_redecided: int
    recognition_changed: int
    success_redecided: int
    success_changed: int
    never_executed: int

    def lines(self, settings: Settings) -> list[str]:
        out = []
        for phrase in settings.describe():
            if phrase.startswith("recognition"):
                out.append(f"{phrase}: {self.recognition_redecided} episodes, {self.recognition_changed} changed")
            else:
                out.append(f"{phrase}: {self.success_redecided} episodes, {self.success_changed} changed")
        if self.never_executed:
            out.append(f"{self.never_executed} episodes recognised only under the new settings were never "
                       "executed and count as not successful (TC is a lower bound)")
        return out


def summarise(decisions: Iterable[Decision]) -> RedecideSummary:
    ds = list(decisions)
    return RedecideSummary(
        episodes=len(ds),
        recognition_redecided=sum(d.recognition_redecided for d in ds),
        recognition_changed=sum(d.recognition_changed for d in ds),
        success_redecided=sum(d.success_redecided for d in ds),
        success_changed=sum(d.success_changed for d in ds),
        never_executed=sum(d.never_executed for d in ds),
    )
