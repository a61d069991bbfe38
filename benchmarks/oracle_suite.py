"""Run the oracle method on a whole suite in-process and print TC per split and per relation.

    python benchmarks/oracle_suite.py [--suite episodes/suites/paper.yaml] [--jobs 2] [--only NAME,...]
    python benchmarks/oracle_suite.py --sensitivity 0.1 [--jobs 2]   # outcome flips under a 0.1 mm shift

Each scene runs the stages of an oracle episode without recording: scene → settle → capture →
GT MRG → task recognition → affordance points from the GT part masks and the recorded depth →
motion plan → execution in SAPIEN → the relation's predicate and the default criteria. A
progress line is printed per scene; at the end a table of TC (task completion) per split and
per relation, and each failure's reason and message. Failure reasons are the fixed list of
DESIGN/issue 3: not recognised, unreachable, grasp slipped, dropped, predicate not met,
physics unstable (plus "error" for an exception, with its message).

``--sensitivity D`` runs every scene twice, as observed and with the observed grasp point moved
D mm along world x (the functional point moves with it: a perception error of D mm), and prints
each scene whose outcome differs and how many flip each way: how much one episode's outcome,
and so a suite's TC, moves under a perturbation far below what perception resolves.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


@dataclass(frozen=True)
class SceneResult:
    name: str
    split: str
    relation: str
    success: bool
    reason: str
    message: str
    wall_s: float
    sim_s: float
    steps_per_s: float


def run_scene(spec, grasp_shift_m: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> SceneResult:
    """One oracle episode of ``spec`` (a SceneSpec), in this process; ``grasp_shift_m`` is added
    to the observed grasp point before planning."""
    from dataclasses import replace

    import numpy as np

    from mrg_pipeline.methods import make_method
    from mrg_pipeline.outcome.criteria import load_criteria
    from mrg_pipeline.outcome.predicates import measure
    from mrg_pipeline.scene.instantiate import instantiate
    from mrg_pipeline.sim import layout
    from mrg_pipeline.sim.world import World
    from mrg_pipeline.stages.affordance import affordance_points
    from mrg_pipeline.stages.capture import capture
    from mrg_pipeline.stages.execute import execute
    from mrg_pipeline.stages.motion import observed_obstacles, plan_motion
    from mrg_pipeline.stages.recognition import recognise
    from mrg_pipeline.types import TaskRequest

    t0 = time.perf_counter()
    relation = "?"
    try:
        scene = instantiate(spec)
        task = scene.task
        relation = task.relation.label
        world = World(scene, layout.camera_pose())
        world.settle()
        cap, gt = capture(world, np.random.default_rng(spec.seed))
        method = make_method("oracle", gt)
        graph = method.build_mrg(cap)
        req = TaskRequest(task, gt.boxes[task.subject], gt.boxes[task.object])
        rec = recognise(graph, req)
        if not rec.recognised:
            return SceneResult(spec.name, spec.split, relation, False, "not recognised", "", time.perf_counter() - t0, 0.0, 0.0)
        pts = affordance_points(task.relation, method.segment(cap, rec.subject_box), method.segment(cap, rec.object_box), cap)
        if any(grasp_shift_m):
            pts = replace(pts, grasp_point=tuple(float(a + b) for a, b in zip(pts.grasp_point, grasp_shift_m)))
        plan = plan_motion(pts, world.robot.qpos(), observed_obstacles(graph, rec, cap, pts))
        if not plan.reachable:
            return SceneResult(spec.name, spec.split, relation, False, "unreachable", plan.error, time.perf_counter() - t0, 0.0, 0.0)
        held = scene.objects[task.object if pts.grasped == "object" else task.subject].name
        te = time.perf_counter()
        ex = execute(world, plan.trajectory, held)
        exec_s = time.perf_counter() - te
        sps = ex.sim_s / world.physics.timestep / max(exec_s, 1e-9)
        if ex.failure:
            return SceneResult(spec.name, spec.split, relation, False, ex.failure, ex.message, time.perf_counter() - t0, ex.sim_s, sps)
        meas = measure(task.relation, task, scene.objects, ex.trace)
        ok, failed = load_criteria().decide(task.relation, meas)
        msg = ", ".join(failed) if failed else ", ".join(f"{k}={v:.3g}" for k, v in meas.items())
        return SceneResult(spec.name, spec.split, relation, ok, "" if ok else "predicate not met", msg,
                           time.perf_counter() - t0, ex.sim_s, sps)
    except Exception as err:  # a bug, reported as such rather than stopping the suite
        return SceneResult(spec.name, spec.split, relation, False, "error", f"{type(err).__name__}: {err}",
                           time.perf_counter() - t0, 0.0, 0.0)


def _line(k: int, n: int, r: SceneResult) -> str:
    status = "ok  " if r.success else "FAIL"
    tail = r.message if r.success else f"{r.reason}: {r.message}"
    return f"[{k:2d}/{n}] {status} {r.name:<18} {r.relation:<8} {r.wall_s:5.1f}s  {tail[:150]}"


def _table(results: list[SceneResult]) -> str:
    def tc(rows: list[SceneResult]) -> str:
        return f"{100 * sum(r.success for r in rows) / len(rows):5.1f}% ({sum(r.success for r in rows)}/{len(rows)})" if rows else "   -"

    by_split: dict[str, list[SceneResult]] = defaultdict(list)
    by_rel: dict[str, list[SceneResult]] = defaultdict(list)
    for r in results:
        by_split[r.split].append(r)
        by_rel[r.relation].append(r)
    rels = sorted(by_rel)
    out = ["", "TC per split and relation (oracle)", f"{'split':<8}" + "".join(f"{x:>16}" for x in rels) + f"{'all':>16}"]
    for split in ("seen", "intra", "inter", *sorted(set(by_split) - {"seen", "intra", "inter"})):
        if split not in by_split:
            continue
        rows = by_split[split]
        out.append(f"{split:<8}" + "".join(f"{tc([r for r in rows if r.relation == x]):>16}" for x in rels) + f"{tc(rows):>16}")
    out.append(f"{'all':<8}" + "".join(f"{tc(by_rel[x]):>16}" for x in rels) + f"{tc(results):>16}")
    fails = [r for r in results if not r.success]
    if fails:
        out += ["", "Failures:"]
        reasons: dict[str, int] = defaultdict(int)
        for r in fails:
            reasons[r.reason] += 1
            out.append(f"  {r.name:<18} {r.relation:<8} {r.reason}: {r.message}")
        out.append("  by reason: " + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items())))
    walls = sorted(r.wall_s for r in results)
    sps = [r.steps_per_s for r in results if r.steps_per_s > 0]
    out += ["", f"wall per episode: median {walls[len(walls) // 2]:.1f} s, max {walls[-1]:.1f} s; "
            f"physics steps/s during execution: median {sorted(sps)[len(sps) // 2]:.0f}" if sps else ""]
    return "\n".join(out)


def _run_job(job: tuple) -> SceneResult:
    """One (scene, grasp shift) job: :func:`run_scene` for a process pool."""
    spec, shift = job
    return run_scene(spec, shift)


def _flips(plain: list[SceneResult], shifted: list[SceneResult], mm: float) -> str:
    """The scenes whose outcome differs between the plain and the shifted run, and the counts."""
    out = ["", f"Outcome as observed / with the grasp point moved {mm:g} mm along x"]
    lost = gained = other = 0
    for a, b in zip(plain, shifted):
        if a.success != b.success or a.reason != b.reason:
            out.append(f"  {a.name:<18} {a.relation:<8} {a.reason or 'success'} -> {b.reason or 'success'}")
            lost += a.success and not b.success
            gained += b.success and not a.success
            other += a.success == b.success
    n = len(plain)
    out.append(f"  {lost + gained} of {n} flip (success -> failure {lost}, failure -> success {gained}); "
               f"{other} more change their failure reason; TC {sum(r.success for r in plain)} -> "
               f"{sum(r.success for r in shifted)} of {n}")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--suite", default=str(ROOT / "episodes" / "suites" / "paper.yaml"))
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--only", default="", help="comma-separated scene names (default: all)")
    ap.add_argument("--sensitivity", type=float, default=None, metavar="MM",
                    help="also run every scene with the grasp point moved MM mm along x and list the flips")
    args = ap.parse_args(argv)
    from mrg_pipeline.scene.suite import load_suite

    suite = load_suite(args.suite)
    specs = list(suite.scenes)
    if args.only:
        keep = set(args.only.split(","))
        specs = [s for s in specs if s.name in keep]
    n = len(specs)
    t0 = time.perf_counter()
    shifts = [(0.0, 0.0, 0.0)] + ([(args.sensitivity / 1000.0, 0.0, 0.0)] if args.sensitivity is not None else [])
    jobs = [(spec, shift) for shift in shifts for spec in specs]
    results: list[SceneResult] = []
    if args.jobs > 1:
        with mp.get_context("spawn").Pool(args.jobs) as pool:
            for k, r in enumerate(pool.imap(_run_job, jobs), 1):
                results.append(r)
                print(_line(k, len(jobs), r), flush=True)
    else:
        for k, job in enumerate(jobs, 1):
            r = _run_job(job)
            results.append(r)
            print(_line(k, len(jobs), r), flush=True)
    print(_table(results[:n]))
    if args.sensitivity is not None:
        print(_flips(results[:n], results[n:], args.sensitivity))
    print(f"total {time.perf_counter() - t0:.0f} s for {len(jobs)} episodes with {args.jobs} job(s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
