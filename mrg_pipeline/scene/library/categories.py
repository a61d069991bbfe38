"""The category registry of the object library and deterministic instance generation.

``make_instance(category, split, rng, overrides)`` draws every parameter of the category
from its ranges for ``split`` (in declaration order, from ``rng``), replaces the overridden
ones, and builds the :class:`~mrg_pipeline.scene.library.model.ObjectModel`. Seen categories
are defined on the splits ``seen`` and ``intra`` (held-out ranges); novel ones only on
``inter``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from mrg_pipeline.errors import SpecError, UnknownNameError
from mrg_pipeline.scene.library.foods import FOOD_SPECS
from mrg_pipeline.scene.library.model import ObjectModel
from mrg_pipeline.scene.library.params import ChoiceParam, FloatParam, Param
from mrg_pipeline.scene.library.tools import TOOL_SPECS
from mrg_pipeline.types import SPLITS


@dataclass(frozen=True)
class Category:
    """An object category: its parameters (ranges per split) and its geometry builder."""

    name: str
    kind: str  # "tool" | "food"
    novel: bool
    params: tuple[Param, ...]
    builder: Callable[[Mapping[str, Any], str], ObjectModel]

    @property
    def splits(self) -> tuple[str, ...]:
        return ("inter",) if self.novel else ("seen", "intra")

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def ranges(self, split: str) -> dict[str, Any]:
        """Each parameter's intervals (numeric) or options (categorical) in ``split``."""
        self._check_split(split)
        return {p.name: (p.ranges[split] if isinstance(p, FloatParam) else p.options[split]) for p in self.params}

    def _check_split(self, split: str) -> None:
        if split not in SPLITS:
            raise UnknownNameError(f"unknown split {split!r} (known: {', '.join(SPLITS)})")
        if split not in self.splits:
            which = "a novel (inter-class) category" if self.novel else "a seen category"
            raise SpecError("library", f"{self.name}.split",
                            f"{self.name} is {which}; it exists in the split(s) {', '.join(self.splits)}, not {split!r}")

    def sample_params(self, rng: np.random.Generator, split: str) -> dict[str, Any]:
        """Draw every parameter in declaration order from its ``split`` ranges."""
        self._check_split(split)
        return {p.name: p.sample(rng, split) for p in self.params}

    def validate(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Check names and values (a value must lie in the range of some split); returns a
        copy with numbers as floats. Raises :class:`SpecError` naming ``category.param``."""
        out: dict[str, Any] = {}
        for key, value in values.items():
            if key not in self.param_names:
                raise SpecError("library", f"{self.name}.{key}",
                                f"unknown parameter (known: {', '.join(self.param_names)})")
            prm = self.param(key)
            if not prm.allowed(value):
                kind = "a number" if isinstance(prm, FloatParam) else "one of the options"
                raise SpecError("library", f"{self.name}.{key}",
                                f"{value!r} is not {kind} in any split's range: {prm.describe()}")
            out[key] = float(value) if isinstance(prm, FloatParam) else str(value)
        return out

    def build(self, params: Mapping[str, Any], split: str | None = None) -> ObjectModel:
        """Build the model of a complete parameter set (validated first)."""
        values = self.validate(params)
        missing = [n for n in self.param_names if n not in values]
        if missing:
            raise SpecError("library", f"{self.name}.{missing[0]}", "missing parameter")
        return self.builder(values, split or self.split_of(values))

    def split_of(self, params: Mapping[str, Any]) -> str:
        """The first split whose ranges hold every parameter value ("custom" if none)."""
        for s in self.splits:
            if all(self.param(k).in_split(v, s) for k, v in params.items()):  # type: ignore[arg-type]
                return s
        return "custom"


def _registry() -> dict[str, Category]:
    cats: dict[str, Category] = {}
    for kind, specs in (("tool", TOOL_SPECS), ("food", FOOD_SPECS)):
        for name, novel, params, builder in specs:
            cats[name] = Category(name, kind, novel, params, builder)
    return cats


#: Every category by name: the paper's 13 tools, seen foods, novel tools and foods.
CATEGORIES: dict[str, Category] = _registry()

#: The categories of the SMRD dataset (the paper's Table I).
PAPER_TOOLS: tuple[str, ...] = ("pan", "spatula", "plate", "knife", "bowl", "cloth", "fork", "mug", "spoon",
                                "brush", "cup", "pot", "can")


def get_category(name: str) -> Category:
    try:
        return CATEGORIES[name]
    except KeyError:
        raise UnknownNameError(f"unknown object category {name!r} (known: {', '.join(CATEGORIES)})") from None


def categories_for_split(split: str) -> tuple[str, ...]:
    """Names of the categories that exist in ``split``."""
    return tuple(n for n, c in CATEGORIES.items() if split in c.splits)


def make_instance(category: str, split: str, rng: np.random.Generator,
                  overrides: Mapping[str, Any] | None = None) -> ObjectModel:
    """A deterministic instance: parameters drawn from ``rng`` for ``split``, then ``overrides``
    (validated: unknown names and values outside every split's range raise :class:`SpecError`)."""
    cat = get_category(category)
    params = cat.sample_params(rng, split)
    params.update(cat.validate(overrides or {}))
    return cat.builder(params, split)


__all__ = ["Category", "CATEGORIES", "PAPER_TOOLS", "get_category", "categories_for_split", "make_instance",
           "ChoiceParam", "FloatParam"]
