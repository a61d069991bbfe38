"""What every console script shares: one-line errors, exit codes and argparse value types."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

from mrg_pipeline.errors import MrgError


def run_main(prog: str, body: Callable[[Sequence[str] | None], int], argv: Sequence[str] | None = None) -> int:
    """Run a command body; a user error becomes ``prog: error: <one line>`` and its exit code."""
    try:
        return body(argv)
    except MrgError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


def positive_int(text: str) -> int:
    """An argparse ``type``: an integer >= 1 (jobs, cut-offs, counts)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return v
