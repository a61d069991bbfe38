"""Suites: named lists of scene specs, e.g. ``episodes/suites/paper.yaml``.

A suite file holds ``name``, ``description`` and ``scenes`` (a list of scene specs in the
format of :mod:`mrg_pipeline.scene.spec`, each with a unique ``name``). Any suite scene can be
run on its own by name: ``mrg-run --scene paper-seen-01``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mrg_pipeline.errors import SpecError
from mrg_pipeline.scene.spec import SceneSpec, _Fields, load_yaml, parse_scene


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    scenes: tuple[SceneSpec, ...]
    source: str

    def by_split(self) -> dict[str, list[SceneSpec]]:
        out: dict[str, list[SceneSpec]] = {}
        for s in self.scenes:
            out.setdefault(s.split, []).append(s)
        return out


def suites_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "episodes" / "suites"


def parse_suite(data, source: str) -> Suite:
    top = _Fields(source, "", data, {"name", "description", "scenes"}, {"name", "scenes"})
    raw = top.get("scenes")
    if not isinstance(raw, list) or not raw:
        raise SpecError(source, "scenes", "expected a non-empty list of scene specs")
    scenes = tuple(parse_scene(s, source=source, path=f"scenes[{i}]") for i, s in enumerate(raw))
    seen: set[str] = set()
    for i, s in enumerate(scenes):
        if s.name in seen:
            raise SpecError(source, f"scenes[{i}].name", f"duplicate scene name {s.name!r}")
        seen.add(s.name)
    return Suite(top.text("name"), str(top.get("description", "")), scenes, source)


def load_suite(path: str | Path) -> Suite:
    p = Path(path)
    if not p.suffix and not p.exists():
        p = suites_dir() / f"{p}.yaml"
    return parse_suite(load_yaml(p), source=str(p))


def find_suite_scene(name: str) -> SceneSpec | None:
    """The scene called ``name`` in any suite of ``episodes/suites``, or None."""
    for path in sorted(suites_dir().glob("*.yaml")):
        for spec in load_suite(path).scenes:
            if spec.name == name:
                return spec
    return None
