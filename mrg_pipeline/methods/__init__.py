"""MRG methods behind one interface (:class:`~mrg_pipeline.methods.base.Method`)."""

from mrg_pipeline.methods.base import METHODS, Method, MethodUnavailable, make_method

__all__ = ["METHODS", "Method", "MethodUnavailable", "make_method"]
