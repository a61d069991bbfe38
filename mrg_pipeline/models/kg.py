"""The DKG baseline's knowledge graph: (category, relation, category) triples from training GT.

The paper's DKG (after Saxena et al.'s RoboBrain) "consists of an object detector pretrained on
SMRD in conjunction with a knowledge graph constructed from GT manipulation relationships".
Here the knowledge graph is counted from the GT MRGs of the training images:

* ``pairs[(a, b)]``: how many ordered pairs (i, j), i ≠ j, of visible objects of an image have
  categories (a, b), summed over the training images;
* ``counts[(a, r, b)]``: how many of those pairs hold the GT relation r;
* the **score** of a triple is ``counts[(a, r, b)] / pairs[(a, b)]`` — the frequency with which
  two objects of these categories, seen together, stand in that relation (the GT depends on the
  geometry too, e.g. *contain* needs the item to fit, so a score can be below 1).

Only triples seen at least ``min_count`` times (default 1) are kept. :meth:`lookup` gives the
relations of a category pair, best first. The graph is stored as JSON (``to_dict`` /
``from_dict``), beside the detector's checkpoint; no pickle.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

from mrg_pipeline.errors import MrgError
from mrg_pipeline.types import Relation

KG_SCHEMA = "mrg-dkg-kg/1"


@dataclass(frozen=True)
class KnowledgeGraph:
    categories: tuple[str, ...]
    scores: Mapping[tuple[str, int, str], float]  # (subject category, relation id, object category) -> score
    counts: Mapping[tuple[str, int, str], int] = field(default_factory=dict)
    pairs: Mapping[tuple[str, str], int] = field(default_factory=dict)

    def lookup(self, subject: str, obj: str) -> list[tuple[Relation, float]]:
        """The relations the graph holds from ``subject`` to ``obj`` (categories), best score first."""
        found = [(Relation(r), s) for (a, r, b), s in self.scores.items() if a == subject and b == obj]
        return sorted(found, key=lambda t: (-t[1], int(t[0])))

    def table(self) -> dict[tuple[str, str], list[tuple[Relation, float]]]:
        """Every category pair of the graph with its relations (best first)."""
        out: dict[tuple[str, str], list[tuple[Relation, float]]] = {}
        for (a, r, b), s in self.scores.items():
            out.setdefault((a, b), []).append((Relation(r), s))
        return {k: sorted(v, key=lambda t: (-t[1], int(t[0]))) for k, v in out.items()}

    def to_dict(self) -> dict[str, Any]:
        triples = [{"subject": a, "relation": Relation(r).label, "object": b, "count": int(self.counts.get((a, r, b), 0)),
                    "pairs": int(self.pairs.get((a, b), 0)), "score": float(s)}
                   for (a, r, b), s in sorted(self.scores.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2]))]
        return {"schema": KG_SCHEMA, "categories": list(self.categories), "triples": triples}

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "KnowledgeGraph":
        if d.get("schema") != KG_SCHEMA:
            raise MrgError(f"knowledge graph has schema {d.get('schema')!r}, expected {KG_SCHEMA!r}")
        scores, counts, pairs = {}, {}, {}
        try:
            for t in d["triples"]:
                key = (str(t["subject"]), int(Relation.parse(t["relation"])), str(t["object"]))
                scores[key] = float(t["score"])
                counts[key] = int(t.get("count", 0))
                pairs[(key[0], key[2])] = int(t.get("pairs", 0))
            cats = tuple(d["categories"])
        except (KeyError, TypeError, ValueError) as err:
            raise MrgError(f"knowledge graph is malformed ({type(err).__name__}: {err})") from None
        return KnowledgeGraph(cats, scores, counts, pairs)


def build_kg(samples: Iterable[tuple[Sequence[str], Iterable[tuple[int, int, int]]]], min_count: int = 1,
             categories: Sequence[str] | None = None) -> KnowledgeGraph:
    """The graph of ``samples``: each ``(categories of the image's objects, GT relations
    (subject index, relation id, object index))``; a relation is counted once per ordered pair."""
    pairs: Counter = Counter()
    counts: Counter = Counter()
    seen: set[str] = set()
    for cats, rels in samples:
        cats = list(cats)
        seen.update(cats)
        for i, a in enumerate(cats):
            for j, b in enumerate(cats):
                if i != j:
                    pairs[(a, b)] += 1
        for s, r, o in set((int(s), int(r), int(o)) for s, r, o in rels):
            if s == o:
                continue
            counts[(cats[s], r, cats[o])] += 1
    scores = {k: c / pairs[(k[0], k[2])] for k, c in counts.items() if c >= min_count and pairs[(k[0], k[2])] > 0}
    kept_counts = {k: counts[k] for k in scores}
    kept_pairs = {(a, b): pairs[(a, b)] for (a, _, b) in scores}
    return KnowledgeGraph(tuple(categories) if categories is not None else tuple(sorted(seen)), scores, kept_counts, kept_pairs)


def record_categories(record) -> list[str]:
    """The categories of an :class:`~mrg_pipeline.models.data.ImageRecord`'s GT objects, in its local order."""
    by_index = {o["index"]: o["category"] for o in record.annotation["objects"]}
    return [by_index[i] for i in record.object_indices]


def kg_from_records(records: Iterable, min_count: int = 1, categories: Sequence[str] | None = None) -> KnowledgeGraph:
    """The graph of the GT of dataset records (their visible objects and relations)."""
    return build_kg(((record_categories(r), r.relations) for r in records), min_count, categories)
