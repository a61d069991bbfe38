"""``mrg-run``: run one episode of a scene through every stage and record it to one MCAP file."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path
from typing import Callable, NoReturn, Sequence, TypeVar

from mrg_pipeline import interrupts
from mrg_pipeline.cli._common import run_main
from mrg_pipeline.errors import MrgError, UnknownNameError
from mrg_pipeline.scene.spec import load_scene, parse_task_option

T = TypeVar("T")

DEFAULT_SCENE = "kitchen-demo"


def build_parser() -> argparse.ArgumentParser:
    from mrg_pipeline.episode import METHODS, POINT_CHOICES

    p = argparse.ArgumentParser(
        prog="mrg-run",
        description=(
            "Run one manipulation episode in simulation (scene, capture, MRG, task recognition, "
            "affordance, motion, execution, outcome) and record every stage to one .mcap file. "
            "Prints the file's path. Stages not implemented in this version are recorded as "
            "'not available'."
        ),
    )
    p.add_argument("--scene", default=None, help=f"scene name in episodes/scenes, suite scene name, or a YAML file (default: {DEFAULT_SCENE})")
    p.add_argument("--method", default=None, help=f"MRG method: {', '.join(METHODS)} (default: arnet; with --from-episode: OLD's)")
    p.add_argument("--variant", choices=("base", "att", "ct", "att+ct"), help="AR-Net variant (default att+ct)")
    p.add_argument("--checkpoint", help="AR-Net checkpoint (.safetensors; default: the shipped one of the variant)")
    p.add_argument("--point-choice", choices=POINT_CHOICES, default=None,
                   help="the grasp point's 'middle' of the grasp region: centroid (the paper's midpoint), medoid or "
                        "peak (distance-transform maximum); default centroid, with --from-episode OLD's; recorded in "
                        "the episode record")
    p.add_argument("--seed", type=int, help="override the scene's seed (objects, placement, task, camera jitter)")
    p.add_argument("--jitter", type=int, metavar="N",
                   help="placement jitter seed (≥ 1): move every object by at most --jitter-um on the table, to "
                        "measure how sensitive the outcome is (recorded in the scene spec)")
    p.add_argument("--jitter-um", type=float, default=None, metavar="R",
                   help="with --jitter: the jitter's radius in micrometres (default 1, at most 1000)")
    p.add_argument("--task", help="override the task: auto, REL (e.g. scoop) or REL:SUBJECT:OBJECT (object indices)")
    p.add_argument("--out", type=Path, help="output .mcap file or directory (default: episodes/runs/<scene>/)")
    p.add_argument("--dry-run", action="store_true", help="print the scene's objects and GT MRG, simulate nothing")
    p.add_argument("--quiet", action="store_true", help="print only the output path")
    p.add_argument("--from-episode", type=Path, metavar="OLD.mcap",
                   help="re-run a recorded episode from --from-stage: its capture reused bit for bit, its world "
                        "rebuilt and checked against the recorded initial state; the new file names OLD as its parent")
    p.add_argument("--from-stage", metavar="STAGE", help="with --from-episode: mrg, affordance or motion")
    return p


def _resolve_out(out: Path | None, spec, method: str) -> Path:
    from mrg_pipeline.episode import default_output

    if out is None:
        return default_output(spec, method)
    if out.suffix == ".mcap":
        return out
    if out.suffix:
        raise MrgError(f"--out {out}: expected a directory or a file ending in .mcap")
    return out / default_output(spec, method).name


def describe(scene) -> str:
    """A human-readable listing of a scene's objects and GT MRG."""
    spec = scene.spec
    jitter = spec.placement_jitter
    moved = f", placement jitter seed {jitter.seed} of {jitter.radius_um:g} um" if jitter.active else ""
    lines = [f"scene {spec.name} (split {spec.split}, seed {spec.seed}{moved}, from {spec.source})", "objects:"]
    for o in scene.objects:
        x, y, _ = o.pose.p
        extra = f", {o.beads} beads" if o.beads else ""
        lines.append(f"  [{o.index}] {o.name:<12} {o.kind:<4} at x={x:+.3f} y={y:+.3f}{extra}")
    lines.append(f"GT MRG ({len(scene.triplets)} relationships):")
    for t in scene.triplets:
        mark = "  <- task" if t == scene.task else ""
        lines.append(f"  {scene.objects[t.subject].name} --{t.relation.label}--> {scene.objects[t.object].name}{mark}")
    return "\n".join(lines)


def _body(argv: Sequence[str] | None) -> int:
    from mrg_pipeline.episode import METHODS, run_episode
    from mrg_pipeline.scene.instantiate import instantiate

    args = build_parser().parse_args(argv)
    if args.from_episode is not None or args.from_stage is not None:
        return _from_episode(args)
    args.scene = args.scene or DEFAULT_SCENE
    args.method = args.method or "arnet"
    if args.method not in METHODS:
        raise UnknownNameError(f"unknown method {args.method!r} (known: {', '.join(METHODS)})")
    spec = load_scene(args.scene)
    if args.seed is not None:
        if args.seed < 0:
            raise MrgError(f"--seed {args.seed}: must be a non-negative integer")
        spec = spec.with_overrides(seed=args.seed)
    if args.jitter is not None:
        spec = spec.with_overrides(placement_jitter=_jitter(args.jitter, args.jitter_um))
    elif args.jitter_um is not None:
        raise MrgError("--jitter-um goes with --jitter N")
    if args.task is not None:
        spec = spec.with_overrides(task=parse_task_option(args.task, len(spec.objects)))
    if args.dry_run:
        print(describe(instantiate(spec)))
        return 0
    out = _resolve_out(args.out, spec, args.method)

    def progress(stage: str, status: str, wall: float) -> None:
        if not args.quiet:
            print(f"mrg-run: {stage:<12} {status:<14} {wall:6.2f} s", file=sys.stderr, flush=True)

    result = _interruptible(out, lambda: run_episode(
        spec, args.method, out, progress=progress, variant=args.variant, checkpoint=args.checkpoint,
        point_choice=args.point_choice or "centroid"))
    print(result.path)
    return 0


def _jitter(seed: int, radius_um: float | None):
    from mrg_pipeline.bench.jobs import parse_jitter_um
    from mrg_pipeline.scene.spec import PlacementJitterSpec

    if seed < 1:
        raise MrgError(f"--jitter {seed}: expected an integer ≥ 1 (the jitter's seed)")
    return PlacementJitterSpec(seed, parse_jitter_um(1.0 if radius_um is None else radius_um))


def _from_episode(args: argparse.Namespace) -> int:
    """``--from-episode OLD --from-stage STAGE``: see mrg_pipeline.bench.restage."""
    from mrg_pipeline.bench.restage import check_stage, rerun_episode
    from mrg_pipeline.episode import METHODS

    if args.from_episode is None or args.from_stage is None:
        raise MrgError("--from-episode and --from-stage go together (e.g. --from-episode OLD.mcap --from-stage mrg)")
    check_stage(args.from_stage)
    clash = [o for o, v in (("--scene", args.scene), ("--seed", args.seed), ("--jitter", args.jitter),
                            ("--jitter-um", args.jitter_um), ("--task", args.task),
                            ("--dry-run", args.dry_run or None)) if v is not None]
    if clash:
        raise MrgError(f"{clash[0]} does not go with --from-episode (the scene, seed and task are OLD's)")
    method = args.method
    if method is not None and method not in METHODS:
        raise UnknownNameError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    if args.checkpoint is not None and not Path(args.checkpoint).is_file():
        raise MrgError(f"--checkpoint {args.checkpoint}: no such file")
    from mrg_pipeline.bench.jobs import restaged_name
    from mrg_pipeline.record.reader import EpisodeReader

    old = args.from_episode
    recorded = EpisodeReader(old).episode  # RecordingError: missing, not MCAP, not an episode
    name = restaged_name(old, args.from_stage, method or recorded.get("method", "")) + ".mcap"
    if args.out is None:  # beside mrg-run's own recordings of that scene
        scene = recorded.get("scene", "")
        folder = scene if re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", scene) else "rerun"
        out = Path(__file__).resolve().parents[2] / "episodes" / "runs" / folder / name
    elif args.out.suffix == ".mcap":
        out = args.out
    elif args.out.suffix:
        raise MrgError(f"--out {args.out}: expected a directory or a file ending in .mcap")
    else:
        out = args.out / name
    if out.resolve() == old.resolve():
        raise MrgError(f"--out {out}: is OLD itself; choose another file")

    def progress(stage: str, status: str, wall: float) -> None:
        if not args.quiet:
            print(f"mrg-run: {stage:<12} {status:<14} {wall:6.2f} s", file=sys.stderr, flush=True)

    result = _interruptible(out, lambda: rerun_episode(
        old, args.from_stage, out, method=method, variant=args.variant, checkpoint=args.checkpoint,
        progress=progress, point_choice=args.point_choice))
    print(result.path)
    return 0


def _interruptible(out: Path, run: Callable[[], T]) -> T:
    """``run()``, with Ctrl-C ending the process as :func:`_interrupted` (also when a C
    extension reported the interrupt as another exception, :mod:`mrg_pipeline.interrupts`)."""
    try:
        with interrupts.raised():
            return run()
    except KeyboardInterrupt:
        _interrupted(out)


def _interrupted(out: Path) -> NoReturn:
    """Ctrl-C: the episode file is already closed and marked interrupted; exit 130 at once.

    Not through the interpreter's normal shutdown: interrupted inside the capture's rendering,
    the renderer's teardown at exit crashed the process (SIGSEGV, or SIGINT re-raised, with
    SIGINT 1–4.5 s into kitchen-demo's capture), which would report a clean interrupt as a crash.
    """
    print(f"mrg-run: interrupted; the partial episode is in {out} (marked interrupted)", file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(130)


def main(argv: Sequence[str] | None = None) -> int:
    return run_main("mrg-run", _body, argv)


if __name__ == "__main__":
    sys.exit(main())
