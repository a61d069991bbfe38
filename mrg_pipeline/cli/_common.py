"""What every console script shares: one-line errors and exit codes."""

from __future__ import annotations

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
