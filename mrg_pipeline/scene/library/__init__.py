"""The procedural kitchen object library: categories, parameter ranges and mesh generation."""

from mrg_pipeline.scene.library.categories import CATEGORIES, Category, categories_for_split, make_instance

__all__ = ["CATEGORIES", "Category", "categories_for_split", "make_instance"]
