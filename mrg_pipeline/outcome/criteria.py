"""Success criteria: one threshold set per relation, loaded from YAML and validated.

A criterion named ``min_X`` passes when measurement ``X ≥ value``, ``max_X`` when
``X ≤ value``; a relation succeeds when all its criteria pass (ManiSkill-style named
predicates, all in one place). The thresholds are recorded with every outcome.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from mrg_pipeline.errors import SpecError
from mrg_pipeline.scene.spec import load_yaml
from mrg_pipeline.types import Relation

DEFAULT_CRITERIA_FILE = Path(__file__).with_name("default_criteria.yaml")

#: The measurement names each relation's predicate produces (see ``predicates``).
MEASUREMENTS: dict[Relation, tuple[str, ...]] = {
    Relation.SCOOP: ("beads_on_head", "object_lift_m"),
    Relation.POUR: ("fraction_in_target",),
    Relation.CUT: ("blade_depth_fraction", "object_motion_m"),
    Relation.CONTAIN: ("centre_inside", "final_speed_mps"),
    Relation.WIPE: ("fraction_removed",),
    Relation.DUMP: ("fraction_in_target",),
}


@dataclass(frozen=True)
class Criteria:
    """Thresholds per relation: ``{relation: {"min_x" | "max_x": value}}``."""

    thresholds: Mapping[Relation, Mapping[str, float]]
    source: str = str(DEFAULT_CRITERIA_FILE)

    def decide(self, relation: Relation, measurements: Mapping[str, float]) -> tuple[bool, list[str]]:
        """Whether every criterion of ``relation`` passes, and the ones that failed."""
        failed = []
        for key, value in self.thresholds[relation].items():
            kind, name = key.split("_", 1)
            m = measurements.get(name)
            ok = m is not None and (m >= value if kind == "min" else m <= value)
            if not ok:
                failed.append(f"{name}={m if m is None else round(m, 4)} ({'≥' if kind == 'min' else '≤'} {value})")
        return not failed, failed


def parse_criteria(data, source: str) -> Criteria:
    if not isinstance(data, Mapping):
        raise SpecError(source, "<top level>", "expected a mapping of relation -> thresholds")
    out: dict[Relation, dict[str, float]] = {}
    for rel_name, entries in data.items():
        try:
            relation = Relation.parse(str(rel_name))
        except Exception:
            raise SpecError(source, str(rel_name), "unknown relation") from None
        if not isinstance(entries, Mapping) or not entries:
            raise SpecError(source, str(rel_name), "expected a mapping of thresholds")
        out[relation] = {}
        for key, value in entries.items():
            kind, _, name = str(key).partition("_")
            if kind not in ("min", "max") or name not in MEASUREMENTS[relation]:
                allowed = ", ".join(f"min_{m}/max_{m}" for m in MEASUREMENTS[relation])
                raise SpecError(source, f"{rel_name}.{key}", f"unknown criterion (allowed: {allowed})")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SpecError(source, f"{rel_name}.{key}", f"expected a number, got {value!r}")
            out[relation][str(key)] = float(value)
    missing = [r.label for r in Relation if r not in out]
    if missing:
        raise SpecError(source, missing[0], "no criteria for this relation")
    return Criteria(out, source)


def load_criteria(path: str | Path | None = None) -> Criteria:
    p = Path(path) if path is not None else DEFAULT_CRITERIA_FILE
    return parse_criteria(load_yaml(p), str(p))
