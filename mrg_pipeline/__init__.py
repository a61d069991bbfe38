"""mrg-pipeline: a logged robot-episode pipeline for relationship-oriented affordance learning."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("mrg-pipeline")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+source"
