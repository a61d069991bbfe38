"""``mrg-bench``: a suite × methods as independent episode jobs, on local processes or Ray.

Modules, one concern each:

* :mod:`~mrg_pipeline.bench.jobs` — the job list (scene × method, or archived episode ×
  method) and the file name of each job's episode;
* :mod:`~mrg_pipeline.bench.worker` — what one job does in its worker process (runs the
  episode with :func:`mrg_pipeline.episode.run_episode`) and the test-only fault hook;
* :mod:`~mrg_pipeline.bench.local` — a pool of fresh spawned processes, one per attempt;
* :mod:`~mrg_pipeline.bench.ray_backend` — each attempt a Ray task on an existing cluster;
* :mod:`~mrg_pipeline.bench.resume` — which episode files are already complete;
* :mod:`~mrg_pipeline.bench.runner` — retry once, progress lines, the error list;
* :mod:`~mrg_pipeline.bench.restage` — re-running an episode from a stage of a recorded one
  (``mrg-run --from-episode``, ``mrg-bench --from-archive``);
* :mod:`~mrg_pipeline.bench.touched` — which episodes of a suite a perception change touches
  (``benchmarks/touched.py``).
"""
