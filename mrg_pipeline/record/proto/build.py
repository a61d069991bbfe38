"""Regenerate ``mrg_pb2.py`` (and its ``.pyi`` stub) from ``mrg.proto`` with grpc_tools.protoc.

Run ``python -m mrg_pipeline.record.proto.build`` after editing the ``.proto``; the generated
files are committed, so the package needs no compiler at run time. ``grpcio-tools`` is a test
dependency only.
"""

from __future__ import annotations

import sys
import tempfile
from importlib import resources
from pathlib import Path

from mrg_pipeline.errors import RecordingError

PROTO_DIR = Path(__file__).resolve().parent
PROTO_FILE = "mrg.proto"
#: The files protoc generates from :data:`PROTO_FILE`.
GENERATED = ("mrg_pb2.py", "mrg_pb2.pyi")


def generate(out_dir: Path) -> list[Path]:
    """Compile ``mrg.proto`` into ``out_dir``; returns the generated files."""
    try:
        from grpc_tools import protoc
    except ImportError:
        raise RecordingError(
            "grpcio-tools is not installed: pip install 'grpcio-tools>=1.60' to rebuild mrg_pb2.py"
        ) from None
    include = resources.files("grpc_tools") / "_proto"
    out_dir.mkdir(parents=True, exist_ok=True)
    args = [
        "grpc_tools.protoc",
        f"-I{PROTO_DIR}",
        f"-I{include}",
        f"--python_out={out_dir}",
        f"--pyi_out={out_dir}",
        PROTO_FILE,
    ]
    if protoc.main(args) != 0:
        raise RecordingError(f"protoc failed on {PROTO_DIR / PROTO_FILE}")
    return [out_dir / name for name in GENERATED]


def main() -> int:
    """Regenerate the committed files in place (via a temporary folder, then move)."""
    with tempfile.TemporaryDirectory() as tmp:
        for path in generate(Path(tmp)):
            (PROTO_DIR / path.name).write_bytes(path.read_bytes())
            print(PROTO_DIR / path.name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
