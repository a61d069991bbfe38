"""Replay of episode files in the Rerun viewer (DESIGN §9).

* :mod:`.load` opens an episode and reads the small context topics first (scene, stages,
  calibration, graphs, task) so that every later message can be drawn with its meaning;
* :mod:`.log` turns the episode's messages into Rerun archetypes on one recording;
* :mod:`.blueprint` lays the views out;
* :mod:`.entities` names every entity path, shared by the logger, the blueprint and the tests;
* :mod:`.frames`, :mod:`.meshes` and :mod:`.graph` are the geometry, mesh and graph helpers.

:func:`replay_file` is the one-call entry point used by ``mrg-replay``.
"""

from __future__ import annotations

from mrg_pipeline.replay.log import ReplayReport, replay_file

__all__ = ["ReplayReport", "replay_file"]
