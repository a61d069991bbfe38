"""``mrg-score PATH…``: the paper's tables from archived episode files, without simulating.

    mrg-score PATH… [--k 1,3,5] [--iou 0.5] [--per-pair K] [--mrg-threshold T]
              [--criteria FILE] [--by split,method] [--format table|json|csv]
              [--plot OUT.png] [--jobs N] [--strict]

PATHs are directories (searched recursively), glob patterns or files. Files that are not
episodes, partial or damaged are listed with a reason and left out of the rates; episodes of
a method that is not available are counted as *not scored*. ``--mrg-threshold`` / ``--iou``
re-decide recognition from the recorded edges, ``--criteria`` re-decides success from the
recorded measurements, and the report says which results were re-decided.

Exit status: 0; 1 with ``--strict`` when any path or file was missing, partial or
unreadable; 2 on a usage error or when nothing could be read as an episode.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn, Sequence

from mrg_pipeline.cli._common import positive_int, run_main
from mrg_pipeline.errors import MrgError

PROG = "mrg-score"
STRICT_EXIT = 1


class UsageError(MrgError):
    """A bad command line (one line, exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line instead of usage + message
        raise UsageError(f"{message} (see {PROG} --help)")


def _int_list(text: str) -> tuple[int, ...]:
    try:
        ks = tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None
    if not ks or any(k < 1 for k in ks):
        raise argparse.ArgumentTypeError(f"every k must be an integer >= 1, got {text!r}")
    return tuple(dict.fromkeys(ks))


def _unit(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 < v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}")
    return v


def _finite(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def _by(text: str) -> tuple[str, ...]:
    from mrg_pipeline.scoring.tables import GROUP_KEYS

    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in keys if k not in GROUP_KEYS]
    if not keys or bad or len(set(keys)) != len(keys):
        raise argparse.ArgumentTypeError(
            f"expected distinct keys among {', '.join(GROUP_KEYS)}, got {text!r}")
    return keys


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Score archived episode files: RR@k, PR@k, TRR and TC, as the paper's tables.")
    p.add_argument("paths", nargs="+", metavar="PATH", help="episode files, directories or glob patterns")
    p.add_argument("--k", type=_int_list, default=(1, 3), metavar="K,…", help="recall cut-offs (default 1,3)")
    p.add_argument("--iou", type=_unit, default=None, metavar="T",
                   help="IoU threshold of matching (default 0.5, inclusive); also re-decides recognition")
    p.add_argument("--per-pair", type=positive_int, default=None, metavar="K",
                   help="graph constraint: keep the K best relations per ordered pair first")
    p.add_argument("--mrg-threshold", type=_finite, default=None, metavar="T",
                   help="re-decide recognition with this MRG edge-score threshold")
    p.add_argument("--criteria", type=Path, default=None, metavar="FILE",
                   help="re-decide success with this criteria YAML file")
    p.add_argument("--by", type=_by, default=("split", "method"), metavar="KEYS",
                   help="grouping: tables per leading keys, rows per the last (split, method, relation, scene, "
                        "point_choice, machine, jitter; default split,method)")
    p.add_argument("--format", choices=("table", "json", "csv"), default="table", help="output format")
    p.add_argument("--plot", type=Path, default=None, metavar="OUT.png", help="write the overall grouped bar chart")
    p.add_argument("--jobs", type=positive_int, default=None, metavar="N", help="reading processes (default: CPUs)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 when any path or file is missing, partial or unreadable")
    return p


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    from mrg_pipeline.outcome.criteria import load_criteria
    from mrg_pipeline.scoring import archive, tables
    from mrg_pipeline.scoring.matching import DEFAULT_IOU
    from mrg_pipeline.scoring.redecide import Settings

    criteria = None
    if args.criteria is not None:
        if not args.criteria.is_file():
            raise UsageError(f"--criteria {args.criteria}: no such file")
        criteria = load_criteria(args.criteria)  # SpecError: one line naming the field
    if args.plot is not None:
        if args.plot.is_dir():
            raise UsageError(f"--plot {args.plot}: is a directory")
        if not args.plot.parent.exists():
            raise UsageError(f"--plot {args.plot}: folder {args.plot.parent} does not exist")
    jobs = args.jobs or archive.default_jobs()
    items = archive.load(args.paths, jobs=jobs)
    options = tables.ScoreOptions(
        ks=args.k,
        iou=args.iou if args.iou is not None else DEFAULT_IOU,
        per_pair=args.per_pair,
        by=args.by,
        settings=Settings(mrg_threshold=args.mrg_threshold, iou=args.iou, criteria=criteria),
    )
    report = tables.score(items, options)
    readable = report.files["scored"] + report.files[archive.NOT_AVAILABLE]
    if readable == 0:
        first = report.skipped[0] if report.skipped else None
        detail = f" (first: {first.path}: {first.reason})" if first else ""
        raise archive.NoEpisodesError(
            f"none of the {len(report.skipped)} files or paths could be read as an episode{detail}")
    sys.stdout.write(tables.render(report, args.format))
    if args.plot is not None:
        tables.plot_overall(report, str(args.plot))
        print(f"{PROG}: wrote {args.plot}", file=sys.stderr)
    if args.strict and report.skipped:
        print(f"{PROG}: --strict: {len(report.skipped)} files or paths were missing, partial or unreadable",
              file=sys.stderr)
        return STRICT_EXIT
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run_main(PROG, _body, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
