"""The real ``rerun`` CLI for tests (rerun-sdk is a dependency: a missing binary is a failure)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
CHUNK_LINE = re.compile(r"^Chunk\(\S+\) with \d+ rows \([^)]*\) - (\S+) - data columns: \[(.*)\]$")


def run_rerun(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """Run ``rerun ARGS``; a non-zero exit fails the calling test with the output."""
    proc = subprocess.run([RERUN, *args], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, RUST_LOG="warn"))
    assert proc.returncode == 0, f"rerun {' '.join(args)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    return proc


def entities(rrd: Path) -> dict[str, set[str]]:
    """Entity path → data columns, from ``rerun rrd print``."""
    out: dict[str, set[str]] = {}
    for line in run_rerun("rrd", "print", str(rrd)).stdout.splitlines():
        match = CHUNK_LINE.match(line.strip())
        if match:
            out.setdefault(match.group(1), set()).update(match.group(2).split())
    return out
