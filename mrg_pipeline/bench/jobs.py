"""The job list of a bench run and the file name of each job's episode.

A job is one episode: a scene of a suite × a method (``DIR/<scene>_<method>.mcap``; with
``--seed`` the seed is in the name too, ``DIR/<scene>_<method>_s<seed>.mcap``; with ``--jitter``
the placement jitter's seed, ``DIR/<scene>_<method>_j<seed>.mcap``; with
``--point-choice`` the affordance stage's point choice, ``DIR/<scene>_<method>_p<choice>.mcap``), or, for
``--from-archive``, an archived episode re-run from a stage × a method
(``DIR/<parent stem>__from-<stage>_<method>.mcap``). Jobs are independent, small and
picklable: they travel to spawned processes and to Ray workers as they are.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

from mrg_pipeline.errors import MrgError, UnknownNameError
from mrg_pipeline.methods import METHODS
from mrg_pipeline.scene.spec import MAX_PLACEMENT_JITTER_UM, PlacementJitterSpec, SceneSpec


@dataclass(frozen=True)
class Job:
    """One episode to run. ``out`` is absolute (Ray workers share the folder, not the cwd)."""

    name: str  # the file stem, unique in the run
    out: str  # the episode file (.mcap)
    method: str
    scene: SceneSpec | None = None  # a suite scene (None for a re-run of an archived episode)
    parent: str = ""  # the archived episode re-run (``--from-archive``)
    from_stage: str = ""
    variant: str | None = None
    checkpoint: str | None = None
    point_choice: str | None = None  # the affordance stage's grasp-point choice (None: the default / the parent's)
    fault: str = ""  # the test-only fault hook's value (see worker.FAULT_ENV); "" in production

    @property
    def scene_name(self) -> str:
        return self.scene.name if self.scene is not None else ""


def parse_methods(text: str) -> tuple[str, ...]:
    """``arnet,oracle`` → ``("arnet", "oracle")``; every name must be one the runner knows."""
    names = tuple(dict.fromkeys(m.strip() for m in text.split(",") if m.strip()))
    if not names:
        raise MrgError(f"--methods {text!r}: expected a comma-separated list of {', '.join(METHODS)}")
    bad = [m for m in names if m not in METHODS]
    if bad:
        raise UnknownNameError(f"--methods: unknown method {bad[0]!r} (known: {', '.join(METHODS)})")
    return names


def parse_seeds(text: str | None, option: str = "--seed", lowest: int = 0) -> tuple[int, ...]:
    """``--seed 3`` or ``--seed 3,4,5`` → seeds; ``None`` → () (each scene's own seed). The same
    for ``--jitter`` (``lowest`` 1: jitter seed 0 is no jitter)."""
    if text is None:
        return ()
    what = "a non-negative integer" if lowest == 0 else f"an integer ≥ {lowest}"
    try:
        seeds = tuple(dict.fromkeys(int(s) for s in text.split(",") if s.strip()))
    except ValueError:
        raise MrgError(f"{option} {text!r}: expected {what} or a comma-separated list") from None
    if not seeds or any(s < lowest for s in seeds):
        raise MrgError(f"{option} {text!r}: expected {what} or a comma-separated list")
    return seeds


def parse_jitter_um(value: float) -> float:
    """``--jitter-um R``: the placement jitter's radius, in (0, 1000] µm."""
    if not 0.0 < value <= MAX_PLACEMENT_JITTER_UM:
        raise MrgError(f"--jitter-um {value:g}: expected a radius in (0, {MAX_PLACEMENT_JITTER_UM:g}] micrometres")
    return value


def scene_variants(spec: SceneSpec, seeds: Sequence[int] = (), jitters: Sequence[int] = (),
                   jitter_um: float = 1.0) -> list[tuple[SceneSpec, int | None, int | None]]:
    """(spec, seed, jitter seed) for every seed × jitter seed of a scene; ``None``: the spec's own."""
    out = []
    for seed in (seeds or (None,)):
        for jitter in (jitters or (None,)):
            s = spec if seed is None else spec.with_overrides(seed=seed)
            if jitter is not None:
                s = s.with_overrides(placement_jitter=PlacementJitterSpec(jitter, jitter_um))
            out.append((s, seed, jitter))
    return out


def parse_point_choices(text: str | None) -> tuple[str, ...]:
    """``--point-choice medoid`` or ``centroid,medoid,peak`` → choices; ``None`` → () (the default)."""
    from mrg_pipeline.episode import POINT_CHOICES

    if text is None:
        return ()
    choices = tuple(dict.fromkeys(c.strip() for c in text.split(",") if c.strip()))
    bad = [c for c in choices if c not in POINT_CHOICES]
    if not choices or bad:
        raise UnknownNameError(f"--point-choice {text!r}: expected a comma-separated list of {', '.join(POINT_CHOICES)}")
    return choices


def episode_name(scene: str, method: str, seed: int | None = None, point_choice: str | None = None,
                 jitter: int | None = None) -> str:
    name = f"{scene}_{method}" if seed is None else f"{scene}_{method}_s{seed}"
    name = name if jitter is None else f"{name}_j{jitter}"
    return name if point_choice is None else f"{name}_p{point_choice}"


def restaged_name(parent: Path, stage: str, method: str) -> str:
    return f"{parent.stem}__from-{stage}_{method}"


def suite_jobs(scenes: Sequence[SceneSpec], methods: Sequence[str], out_dir: Path, seeds: Sequence[int] = (),
               variant: str | None = None, checkpoint: str | None = None,
               point_choices: Sequence[str] = (), jitters: Sequence[int] = (), jitter_um: float = 1.0) -> list[Job]:
    """Every scene × method (× seed × jitter seed × point choice), scene-major, in the suite's order."""
    out_dir = out_dir.resolve()
    jobs = []
    for spec in scenes:
        variants = scene_variants(spec, seeds, jitters, jitter_um)
        for method in methods:
            for s, seed, jitter in variants:
                for choice in (point_choices or (None,)):
                    name = episode_name(spec.name, method, seed, choice, jitter)
                    jobs.append(Job(name, str(out_dir / f"{name}.mcap"), method, scene=s, variant=variant,
                                    checkpoint=checkpoint, point_choice=choice))
    return jobs


def archive_jobs(parents: Iterable[tuple[Path, str]], methods: Sequence[str], stage: str, out_dir: Path,
                 variant: str | None = None, checkpoint: str | None = None,
                 point_choices: Sequence[str] = ()) -> list[Job]:
    """Every archived episode (path, its recorded method) × method (× point choice); no methods →
    its own."""
    out_dir = out_dir.resolve()
    jobs = []
    for path, recorded in parents:
        for method in (methods or (recorded,)):
            for choice in (point_choices or (None,)):
                name = restaged_name(path, stage, method) + ("" if choice is None else f"_p{choice}")
                jobs.append(Job(name, str(out_dir / f"{name}.mcap"), method, parent=str(path.resolve()),
                                from_stage=stage, variant=variant, checkpoint=checkpoint, point_choice=choice))
    return jobs


def with_fault(jobs: Sequence[Job], fault: str) -> list[Job]:
    """The jobs carrying the test-only fault hook's value (the bench process's environment)."""
    if not fault:
        return list(jobs)
    from dataclasses import replace

    return [replace(j, fault=fault) for j in jobs]
