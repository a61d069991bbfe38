"""The score report: the paper's tables III–V, the overall table, JSON, CSV and the bar chart.

Grouping (``by``, default ``split,method``): every key but the last makes one table per value
(the paper's one table per split), the last key makes the rows (one per method), and the
*overall* table groups by the last key alone (every split pooled). In every cell:

* ``episodes`` — scored episodes; ``not scored`` — episodes of a method that is not available
  (read, counted, never failures); ``errors`` — partial, unreadable or unfinished files whose
  metadata still names the cell (the rest are in the file summary only);
* ``RR@k``, ``PR@k`` — :mod:`~mrg_pipeline.scoring.matching`, micro-averaged over the cell's GT;
* ``TRR``, ``TC`` — :mod:`~mrg_pipeline.scoring.rates`, pooled counts with Wilson intervals.

Grouping by ``relation`` uses the episode's task relation (all of an episode's GT triplets go
with it into RR@k).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

from mrg_pipeline.scoring.archive import (
    MISSING,
    NOT_AVAILABLE,
    SCORED,
    SKIP_KINDS,
    EpisodeRecord,
    Item,
    Skipped,
)
from mrg_pipeline.scoring.matching import DEFAULT_IOU, ImageRelations, Recall, image_from_graphs, image_recall
from mrg_pipeline.scoring.rates import Rate
from mrg_pipeline.scoring.redecide import Decision, RedecideSummary, Settings, decide, summarise
from mrg_pipeline.types import SPLITS, Relation

GROUP_KEYS: tuple[str, ...] = ("split", "method", "relation", "scene", "point_choice", "machine", "jitter")
FORMATS: tuple[str, ...] = ("table", "json", "csv")
ALL = "all"


@dataclass(frozen=True)
class ScoreOptions:
    """How to score: recall cut-offs, IoU threshold, graph constraint, grouping, re-decisions."""

    ks: tuple[int, ...] = (1, 3)
    iou: float = DEFAULT_IOU
    per_pair: int | None = None
    by: tuple[str, ...] = ("split", "method")
    settings: Settings = field(default_factory=Settings)


@dataclass(frozen=True)
class Cell:
    """The scores of one group of episodes."""

    keys: tuple[tuple[str, str], ...]
    episodes: int
    not_scored: int
    errors: int
    rr: tuple[tuple[int, Recall], ...]
    pr: tuple[tuple[int, Recall], ...]
    trr: Rate
    tc: Rate

    def key(self, name: str) -> str:
        return dict(self.keys).get(name, ALL)


@dataclass(frozen=True)
class Report:
    """Everything ``mrg-score`` prints."""

    options: ScoreOptions
    cells: tuple[Cell, ...]  # grouped by every ``by`` key
    overall: tuple[Cell, ...]  # grouped by the last ``by`` key
    total: Cell  # every episode
    files: Mapping[str, int]
    skipped: tuple[Skipped, ...]
    not_scored: tuple[EpisodeRecord, ...]
    redecided: RedecideSummary
    bytes_read: int
    bytes_total: int


@dataclass(frozen=True)
class _Scored:
    record: EpisodeRecord
    decision: Decision
    rr: tuple[Recall, ...]
    pr: tuple[Recall, ...]


def _item_keys(item: EpisodeRecord | Skipped) -> dict[str, str]:
    if isinstance(item, EpisodeRecord):
        return {"split": item.split, "method": item.method, "relation": item.relation, "scene": item.scene,
                "point_choice": item.point_choice, "machine": item.machine, "jitter": item.jitter}
    return {"split": item.split, "method": item.method, "relation": "?", "scene": item.scene, "point_choice": "?",
            "machine": "?", "jitter": "?"}


def _order(name: str) -> Callable[[str], tuple[int, str]]:
    if name == "split":
        return lambda v: (SPLITS.index(v) if v in SPLITS else len(SPLITS), v)
    if name == "relation":
        labels = [r.label for r in Relation]
        return lambda v: (labels.index(v) if v in labels else len(labels), v)
    return lambda v: (0, v)


def _sort_keys(keys: Iterable[tuple[tuple[str, str], ...]]) -> list[tuple[tuple[str, str], ...]]:
    return sorted(set(keys), key=lambda ks: tuple(_order(n)(v) for n, v in ks))


def _cell(keys: tuple[tuple[str, str], ...], scored: Sequence[_Scored], not_scored: int, errors: int,
          ks: Sequence[int]) -> Cell:
    rr = tuple((k, sum((s.rr[i] for s in scored), Recall(0, 0))) for i, k in enumerate(ks))
    pr = tuple((k, sum((s.pr[i] for s in scored), Recall(0, 0))) for i, k in enumerate(ks))
    return Cell(
        keys=keys,
        episodes=len(scored),
        not_scored=not_scored,
        errors=errors,
        rr=rr,
        pr=pr,
        trr=Rate(sum(s.decision.recognised for s in scored), len(scored)),
        tc=Rate(sum(s.decision.success for s in scored), len(scored)),
    )


def _group(by: Sequence[str], scored: Sequence[_Scored], na: Sequence[EpisodeRecord],
           errors: Sequence[Skipped], ks: Sequence[int]) -> tuple[Cell, ...]:
    def key_of(item: EpisodeRecord | Skipped) -> tuple[tuple[str, str], ...]:
        values = _item_keys(item)
        return tuple((name, values[name]) for name in by)

    groups = _sort_keys([key_of(s.record) for s in scored] + [key_of(r) for r in na] + [key_of(e) for e in errors])
    out = []
    for g in groups:
        out.append(_cell(g, [s for s in scored if key_of(s.record) == g], sum(key_of(r) == g for r in na),
                         sum(key_of(e) == g for e in errors), ks))
    return tuple(out)


def score(items: Iterable[Item], options: ScoreOptions = ScoreOptions()) -> Report:
    """Score the read records of an archive (skips are counted and listed)."""
    records = list(items)
    skipped = tuple(sorted((i for i in records if isinstance(i, Skipped)),
                           key=lambda s: (SKIP_KINDS.index(s.kind) if s.kind in SKIP_KINDS else len(SKIP_KINDS), s.path)))
    na = tuple(i for i in records if isinstance(i, EpisodeRecord) and i.status == NOT_AVAILABLE)
    scored: list[_Scored] = []
    for r in records:
        if isinstance(r, EpisodeRecord) and r.status == SCORED:
            assert r.gt is not None
            image: ImageRelations = image_from_graphs(r.gt, r.graph)
            scored.append(_Scored(
                r, decide(r, options.settings),
                tuple(image_recall(image, k, options.iou, options.per_pair, phrase=False) for k in options.ks),
                tuple(image_recall(image, k, options.iou, options.per_pair, phrase=True) for k in options.ks),
            ))
    located = [s for s in skipped if s.method]
    by = tuple(options.by)
    files: dict[str, int] = {"files": sum(s.kind != MISSING for s in skipped) + len(scored) + len(na),
                             "scored": len(scored), NOT_AVAILABLE: len(na)}
    kinds = Counter(s.kind for s in skipped)
    files.update({kind: kinds.get(kind, 0) for kind in SKIP_KINDS})
    return Report(
        options=options,
        cells=_group(by, scored, na, located, options.ks),
        overall=_group(by[-1:], scored, na, located, options.ks),
        total=_cell((), scored, len(na), sum(s.kind != MISSING for s in skipped), options.ks),
        files=files,
        skipped=skipped,
        not_scored=na,
        redecided=summarise(s.decision for s in scored),
        bytes_read=sum(i.bytes_read for i in records),
        bytes_total=sum(i.file_size for i in records),
    )


# ---------------------------------------------------------------------------------------------
# rendering


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f}"


def _rate_text(r: Rate) -> str:
    if r.value is None:
        return "–"
    low, high = r.interval  # type: ignore[misc]
    return f"{100 * r.value:.1f} [{100 * low:.1f}, {100 * high:.1f}]"


def _columns(report: Report) -> list[str]:
    ks = report.options.ks
    return ["episodes", "not scored", "errors"] + [f"RR@{k}" for k in ks] + [f"PR@{k}" for k in ks] + ["TRR [95% CI]", "TC [95% CI]"]


def _row_values(cell: Cell) -> list[str]:
    return ([str(cell.episodes), str(cell.not_scored), str(cell.errors)]
            + [_pct(r.value) for _, r in cell.rr] + [_pct(r.value) for _, r in cell.pr]
            + [_rate_text(cell.trr), _rate_text(cell.tc)])


def _grid(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    fmt = lambda cells: "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))  # noqa: E731
    return [fmt(header), "  ".join("-" * w for w in widths)] + [fmt(r) for r in rows]


def _file_summary(report: Report) -> str:
    f = report.files
    parts = [f"{f['files']} files", f"{f['scored']} episodes scored",
             f"{f[NOT_AVAILABLE]} not scored (method not available)"]
    parts += [f"{f[kind]} {kind}" for kind in SKIP_KINDS if f.get(kind)]
    return ", ".join(parts)


def _settings_line(report: Report) -> str:
    o = report.options
    pp = f"per-pair {o.per_pair}" if o.per_pair else "no graph constraint"
    return f"RR@k/PR@k: top-k by score, IoU ≥ {o.iou:g} (inclusive pixels, +1), {pp}; TRR/TC with 95% Wilson intervals, in %"


def render_table(report: Report) -> str:
    """The paper's layout as aligned text: one table per value of the leading keys, then overall."""
    by = report.options.by
    row_key = by[-1]
    out = [_file_summary(report), _settings_line(report)]
    out += [f"re-decided: {line}" for line in report.redecided.lines(report.options.settings)]
    header = [row_key] + _columns(report)
    sections: dict[tuple[tuple[str, str], ...], list[Cell]] = {}
    for cell in report.cells:
        sections.setdefault(cell.keys[:-1], []).append(cell)
    if len(by) > 1:
        for section, cells in sections.items():
            title = ", ".join(f"{n} {v}" for n, v in section)
            out += ["", f"Table: {title}"]
            out += _grid(header, [[c.key(row_key)] + _row_values(c) for c in cells])
    out += ["", f"Overall (by {row_key}, everything else pooled)"]
    out += _grid(header, [[c.key(row_key)] + _row_values(c) for c in report.overall]
                 + [[ALL] + _row_values(report.total)])
    if report.not_scored:
        out += ["", f"Not scored: method not available ({len(report.not_scored)} episodes)"]
        counts = Counter(r.method for r in report.not_scored)
        out += [f"  {m}: {n} episodes ({next(r.note for r in report.not_scored if r.method == m)})"
                for m, n in sorted(counts.items())]
    if report.skipped:
        out += ["", f"Left out of the rates ({len(report.skipped)} files or paths)"]
        out += [f"  {s.kind:<16} {s.path}: {s.reason}" for s in report.skipped]
    return "\n".join(out) + "\n"


def _recall_json(r: Recall) -> dict[str, Any]:
    return {"value": r.value, "matched": r.matched, "total": r.total}


def _rate_json(r: Rate) -> dict[str, Any]:
    iv = r.interval
    return {"value": r.value, "low": iv[0] if iv else None, "high": iv[1] if iv else None,
            "successes": r.successes, "n": r.n}


def _cell_json(cell: Cell) -> dict[str, Any]:
    return {
        "keys": dict(cell.keys),
        "episodes": cell.episodes,
        "not_scored": cell.not_scored,
        "errors": cell.errors,
        "rr": {str(k): _recall_json(r) for k, r in cell.rr},
        "pr": {str(k): _recall_json(r) for k, r in cell.pr},
        "trr": _rate_json(cell.trr),
        "tc": _rate_json(cell.tc),
    }


def report_dict(report: Report) -> dict[str, Any]:
    """The report as plain JSON-able data."""
    o = report.options
    s = o.settings
    return {
        "settings": {
            "k": list(o.ks), "iou": o.iou, "iou_convention": "inclusive pixel corners (+1)",
            "per_pair": o.per_pair, "by": list(o.by),
            "mrg_threshold": s.mrg_threshold, "recognition_iou": s.iou,
            "criteria": s.criteria.source if s.criteria is not None else None,
        },
        "files": dict(report.files),
        "bytes_read": report.bytes_read,
        "bytes_total": report.bytes_total,
        "redecided": {
            "what": s.describe(),
            "recognition_redecided": report.redecided.recognition_redecided,
            "recognition_changed": report.redecided.recognition_changed,
            "success_redecided": report.redecided.success_redecided,
            "success_changed": report.redecided.success_changed,
            "never_executed": report.redecided.never_executed,
        },
        "cells": [_cell_json(c) for c in report.cells],
        "overall": [_cell_json(c) for c in report.overall],
        "total": _cell_json(report.total),
        "not_scored": [{"path": r.path, "method": r.method, "split": r.split, "reason": "method not available",
                        "note": r.note} for r in report.not_scored],
        "skipped": [{"path": x.path, "kind": x.kind, "reason": x.reason} for x in report.skipped],
    }


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    return value


def render_json(report: Report) -> str:
    return json.dumps(_json_safe(report_dict(report)), indent=2, ensure_ascii=False) + "\n"


def render_csv(report: Report) -> str:
    """One row per cell (``scope`` = cell; only with two or more ``by`` keys), per overall row
    (overall) and the total (total); keys a row does not split by read ``all``."""
    ks = report.options.ks
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["scope", *GROUP_KEYS, "episodes", "not_scored", "errors",
                *[f"rr@{k}" for k in ks], *[f"pr@{k}" for k in ks],
                "trr", "trr_low", "trr_high", "tc", "tc_low", "tc_high"])

    def num(x: float | None) -> str:
        return "" if x is None else f"{x:.6g}"

    def row(scope: str, c: Cell) -> None:
        trr_iv, tc_iv = c.trr.interval or (None, None), c.tc.interval or (None, None)
        w.writerow([scope, *[c.key(k) for k in GROUP_KEYS], c.episodes, c.not_scored, c.errors,
                    *[num(r.value) for _, r in c.rr], *[num(r.value) for _, r in c.pr],
                    num(c.trr.value), num(trr_iv[0]), num(trr_iv[1]), num(c.tc.value), num(tc_iv[0]), num(tc_iv[1])])

    if len(report.options.by) > 1:  # with one key the cells are the overall rows
        for c in report.cells:
            row("cell", c)
    for c in report.overall:
        row("overall", c)
    row("total", report.total)
    return buf.getvalue()


RENDERERS: dict[str, Callable[[Report], str]] = {"table": render_table, "json": render_json, "csv": render_csv}


def render(report: Report, fmt: str) -> str:
    return RENDERERS[fmt](report)


def plot_overall(report: Report, out: str) -> None:
    """The overall grouped bar chart: metric groups (RR@k…, TRR, TC) × one bar per row of the
    overall table, in %, with the Wilson intervals of TRR and TC as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [c for c in report.overall if c.episodes > 0]
    unscored = [c.key(report.options.by[-1]) for c in report.overall if c.episodes == 0]
    row_key = report.options.by[-1]
    n_rr = len(report.options.ks)
    metrics = [f"RR@{k}" for k in report.options.ks] + ["TRR", "TC"]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(metrics) + 0.4 * len(rows)), 4.2), dpi=120)
    width = 0.8 / max(1, len(rows))
    for j, c in enumerate(rows):
        values = [100 * (r.value or 0.0) for _, r in c.rr] + [100 * (rt.value or 0.0) for rt in (c.trr, c.tc)]
        xs = [i - 0.4 + width * (j + 0.5) for i in range(len(metrics))]
        bars = ax.bar(xs, values, width * 0.95, label=f"{c.key(row_key)} (n={c.episodes})")
        lows, highs = [], []
        for rt in (c.trr, c.tc):
            v = rt.value or 0.0
            lo, hi = rt.interval or (v, v)
            lows.append(100 * (v - lo))
            highs.append(100 * (hi - v))
        ax.errorbar(xs[n_rr:], values[n_rr:], yerr=[lows, highs], fmt="none", ecolor="black", capsize=3, lw=1)
        ax.bar_label(bars, labels=[f"{v:.0f}" for v in values], fontsize=7, padding=1)
    if unscored:
        ax.plot([], [], " ", label="not scored: " + ", ".join(unscored))
    ax.set_xticks(range(len(metrics)))
    ax.set_xticklabels(metrics)
    ax.set_ylim(0, 122)
    ax.set_yticks(range(0, 101, 20))
    ax.set_ylabel("%")
    ax.set_title(f"Overall by {row_key} (TRR/TC: 95% Wilson intervals)")
    if rows:
        ax.legend(fontsize=8, loc="upper center", ncol=min(4, len(rows) + bool(unscored)), frameon=False)
    else:
        ax.text(0.5, 0.5, "no scored episodes", transform=ax.transAxes, ha="center")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
