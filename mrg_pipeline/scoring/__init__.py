"""Offline scoring of archived episodes (DESIGN §10): RR@k, PR@k, TRR, TC and their tables.

* :mod:`~mrg_pipeline.scoring.matching` — relationship and phrase detection recall (Lu et al. 2016);
* :mod:`~mrg_pipeline.scoring.rates` — TRR, TC and Wilson intervals;
* :mod:`~mrg_pipeline.scoring.archive` — finding and reading episode files into compact records;
* :mod:`~mrg_pipeline.scoring.redecide` — recognition and success under other settings;
* :mod:`~mrg_pipeline.scoring.tables` — the paper's tables, JSON, CSV and the bar chart;
* :mod:`~mrg_pipeline.scoring.sample_archive` — downscaled copies of episodes for a small archive.
"""
