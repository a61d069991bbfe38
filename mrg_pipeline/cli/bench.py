"""``mrg-bench``: a suite × methods as independent episodes, then the score tables.

    mrg-bench --suite FILE --methods LIST [--jobs N] [--ray ADDRESS] [--out DIR]
              [--timeout S] [--seed N[,N…]] [--jitter N[,N…] [--jitter-um R]] [--point-choice C[,C…]]
              [--variant V] [--checkpoint FILE]
    mrg-bench --from-archive DIR --from-stage mrg|affordance|motion [--methods LIST] [--point-choice C[,C…]]
              [--checkpoint FILE] [--jobs N] [--ray ADDRESS] [--out DIR] [--timeout S]

Every job writes ``DIR/<scene>_<method>.mcap`` (see :mod:`mrg_pipeline.bench.jobs`) in a
fresh worker process; a worker that dies or passes ``--timeout`` is retried once, then
listed as an error episode; a rerun skips the files already complete. At the end the
output folder is scored as ``mrg-score DIR`` would.

Exit status: 0 when every job has a complete episode (a failed task is a result); 1 when
some jobs are error episodes; 2 with a one-line error on bad input.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import NoReturn, Sequence

from mrg_pipeline.cli._common import positive_int, run_main
from mrg_pipeline.errors import MrgError

PROG = "mrg-bench"
ERROR_EXIT = 1
DEFAULT_TIMEOUT_S = 1800.0


class UsageError(MrgError):
    """A bad command line (one line, exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see {PROG} --help)")


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not v > 0 or v != v or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return v


def _parser() -> argparse.ArgumentParser:
    from mrg_pipeline.methods import METHODS

    p = _Parser(prog=PROG, description=(
        "Run every scene of a suite with every method as independent episodes (local processes, or Ray tasks "
        "with --ray), skip those already complete in the output folder, retry a dead or timed-out worker once, "
        "then print the score tables of the output folder (as mrg-score DIR)."))
    p.add_argument("--suite", metavar="FILE", help="suite YAML (or a name in episodes/suites, e.g. paper)")
    p.add_argument("--methods", metavar="LIST",
                   help=f"comma-separated methods among {', '.join(METHODS)} (with --from-archive: default each "
                        "episode's own)")
    p.add_argument("--jobs", type=positive_int, default=None, metavar="N",
                   help="episodes at once (default 1 locally; with --ray the cluster's CPUs)")
    p.add_argument("--ray", metavar="ADDRESS", help="run each episode as a task on this Ray cluster (HOST:PORT or auto)")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="output folder (default episodes/runs/bench-<suite>/; shared by every Ray node)")
    p.add_argument("--timeout", type=_seconds, default=DEFAULT_TIMEOUT_S, metavar="S",
                   help=f"seconds one episode may take before its worker is killed (default {DEFAULT_TIMEOUT_S:g})")
    p.add_argument("--seed", metavar="N[,N…]", help="override every scene's seed; several seeds run each scene once per seed")
    p.add_argument("--jitter", metavar="N[,N…]",
                   help="placement jitter seeds (≥ 1): each scene runs once per seed with every object moved by at "
                        "most --jitter-um on the table (file names end in _j<seed>); the spread of the outcomes is "
                        "the noise floor of a comparison")
    p.add_argument("--jitter-um", type=float, default=1.0, metavar="R",
                   help="the placement jitter's radius in micrometres (default 1, at most 1000)")
    p.add_argument("--point-choice", metavar="C[,C…]",
                   help="the affordance stage's grasp point: centroid (default), medoid or peak; several run each "
                        "episode once per choice (file names end in _p<choice>; mrg-score --by point_choice)")
    p.add_argument("--variant", choices=("base", "att", "ct", "att+ct"), help="AR-Net variant")
    p.add_argument("--checkpoint", metavar="FILE", help="AR-Net checkpoint (.safetensors)")
    p.add_argument("--from-archive", type=Path, metavar="DIR",
                   help="re-run every episode file under DIR from --from-stage instead of running a suite")
    p.add_argument("--from-stage", metavar="STAGE", help="with --from-archive: mrg, affordance or motion")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p


def _archive_parents(folder: Path, stage: str, methods: Sequence[str]):
    """(path, recorded method) of each episode under ``folder``, and the files that cannot be re-run."""
    from mrg_pipeline.bench.restage import read_parent
    from mrg_pipeline.scoring.archive import find_episode_files

    files, _ = find_episode_files([folder])
    parents, problems = [], []
    for f in files:
        if f.suffix != ".mcap":
            continue
        try:
            parent = read_parent(f, stage, None)
        except MrgError as err:
            problems.append((f, str(err)))
            continue
        recorded = parent.episode.get("method", "")
        if stage != "mrg" and methods and recorded not in methods:
            continue  # from a later stage only the episode's own method can run
        parents.append((f, recorded))
    return parents, problems


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    from mrg_pipeline.bench import jobs as J
    from mrg_pipeline.bench.runner import error_report, run_jobs
    from mrg_pipeline.bench.worker import FAULT_ENV

    if (args.suite is None) == (args.from_archive is None):
        raise UsageError("give either --suite FILE --methods LIST, or --from-archive DIR --from-stage STAGE")
    if args.checkpoint is not None and not Path(args.checkpoint).is_file():
        raise UsageError(f"--checkpoint {args.checkpoint}: no such file")
    methods = J.parse_methods(args.methods) if args.methods is not None else ()
    problems: list[tuple[Path, str]] = []
    if args.suite is not None:
        from mrg_pipeline.scene.suite import load_suite

        if args.from_stage is not None:
            raise UsageError("--from-stage goes with --from-archive")
        if not methods:
            raise UsageError("--suite needs --methods (e.g. --methods arnet,dkg,as,oracle)")
        suite = load_suite(args.suite)  # SpecError: one line naming the field
        seeds, jitters = J.parse_seeds(args.seed), J.parse_seeds(args.jitter, "--jitter", lowest=1)
        jitter_um = J.parse_jitter_um(args.jitter_um)
        _check_scenes(suite.scenes, seeds, jitters, jitter_um)
        out = args.out or Path(__file__).resolve().parents[2] / "episodes" / "runs" / f"bench-{suite.name}"
        _check_out(out)
        job_list = J.suite_jobs(suite.scenes, methods, out, seeds, args.variant, args.checkpoint,
                                J.parse_point_choices(args.point_choice), jitters, jitter_um)
    else:
        from mrg_pipeline.bench.restage import check_stage

        if args.from_stage is None:
            raise UsageError("--from-archive needs --from-stage (mrg, affordance or motion)")
        check_stage(args.from_stage)
        if args.seed is not None or args.jitter is not None:
            raise UsageError(f"{'--seed' if args.seed is not None else '--jitter'} does not go with --from-archive "
                             "(each episode keeps its own scene)")
        if args.point_choice is not None and args.from_stage == "motion":
            raise UsageError("--point-choice does not go with --from-stage motion (the recorded affordance points are "
                             "kept); re-run from affordance")
        if not args.from_archive.is_dir():
            raise UsageError(f"--from-archive {args.from_archive}: no such folder")
        out = args.out or Path(__file__).resolve().parents[2] / "episodes" / "runs" / f"bench-from-{args.from_stage}"
        if out.resolve() == args.from_archive.resolve() or args.from_archive.resolve() in out.resolve().parents:
            raise UsageError(f"--out {out}: is inside the archive (its new files would be re-run next time); "
                             "choose a folder outside it")
        _check_out(out)
        parents, problems = _archive_parents(args.from_archive, args.from_stage, methods)
        job_list = J.archive_jobs(parents, methods, args.from_stage, out, args.variant, args.checkpoint,
                                  J.parse_point_choices(args.point_choice))
        names = [j.name for j in job_list]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise UsageError(f"--from-archive {args.from_archive}: two episodes would both write {dup}.mcap")
    job_list = J.with_fault(job_list, os.environ.get(FAULT_ENV, ""))

    if args.ray is not None:
        from mrg_pipeline.bench.ray_backend import RayBackend

        backend = RayBackend(args.ray, args.jobs)
    else:
        from mrg_pipeline.bench.local import LocalBackend

        backend = LocalBackend(args.jobs or 1)

    def log(text: str) -> None:
        if not args.quiet:
            print(f"{PROG}: {text}", file=sys.stderr, flush=True)

    log(f"{len(job_list)} episodes into {out} on {backend.name} ({backend.slots} at once)"
        + (f"; {len(problems)} archived files cannot be re-run" if problems else ""))
    summary = run_jobs(job_list, backend, timeout_s=args.timeout, log=log)
    ran = len(summary.finished) + len(summary.errors)
    log(f"done in {summary.wall_s:.1f} s: {len(summary.finished)} finished, {len(summary.skipped)} already complete, "
        f"{len(summary.retried)} retried, {len(summary.errors)} errors" + (f" ({ran} run)" if ran else ""))
    sys.stdout.write(_tables(out))
    if problems:
        sys.stdout.write(f"Not re-run: {len(problems)} archived files\n" + "".join(f"  {m}\n" for _, m in problems))
    sys.stdout.write(error_report(summary))
    return ERROR_EXIT if summary.errors or problems else 0


def _check_scenes(scenes, seeds: Sequence[int], jitters: Sequence[int], jitter_um: float) -> None:
    """Instantiate every scene (× seed × jitter seed) once here, so a bad one is a one-line error
    before any episode runs rather than an error episode per method."""
    from mrg_pipeline.bench.jobs import scene_variants
    from mrg_pipeline.scene.instantiate import instantiate

    for spec in scenes:
        for variant, _, _ in scene_variants(spec, seeds, jitters, jitter_um):
            instantiate(variant)


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: is a file, expected a folder")
    out.mkdir(parents=True, exist_ok=True)


def _tables(out: Path) -> str:
    """The score tables of the output folder, as ``mrg-score DIR`` prints them."""
    from mrg_pipeline.scoring import archive, tables

    items = archive.load([out], jobs=min(2, archive.default_jobs()))
    report = tables.score(items, tables.ScoreOptions())
    if report.files["scored"] + report.files[archive.NOT_AVAILABLE] == 0:
        return f"No episode in {out} could be scored.\n"
    return tables.render(report, "table")


def main(argv: Sequence[str] | None = None) -> int:
    return run_main(PROG, _body, argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
