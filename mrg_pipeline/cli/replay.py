"""``mrg-replay FILE… [--save OUT.rrd] [--spawn] [--serve-web] [--until SECONDS]``: episodes in Rerun.

Every file becomes one recording (its own recording id) of the application ``mrg-replay``, so
several files open side by side in one viewer, to compare methods on one scene. Without
``--save`` or ``--serve-web`` the viewer is spawned (``--spawn``). ``--save`` writes one
``.rrd`` holding every recording and the blueprint (several files are merged with
``rerun rrd merge``). All files are opened before anything is logged: a missing or unreadable
file is one line on stderr and a non-zero exit. A partial file replays what it holds, with a
warning. ``--until`` replays only up to a sim time, and the viewer then opens on that moment
(the blueprint's time panel follows the end of the data). The blueprint is sent *active*, so
it replaces whatever layout a viewer persisted for the application id from an earlier run.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Sequence

from mrg_pipeline.cli._common import run_main
from mrg_pipeline.errors import MrgError, RecordingError

PROG = "mrg-replay"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Replay episode files (.mcap) in the Rerun viewer.")
    p.add_argument("files", nargs="+", metavar="FILE", help="episode files (.mcap); each one is a recording")
    p.add_argument("--save", metavar="OUT.rrd", help="write the recordings and the blueprint to an .rrd file")
    p.add_argument("--spawn", action="store_true", help="spawn (or connect to) a local Rerun viewer (default "
                   "when neither --save nor --serve-web is given)")
    p.add_argument("--serve-web", action="store_true", help="serve the recordings to a web viewer and wait (Ctrl-C ends)")
    p.add_argument("--web-port", type=int, default=None, help="port of the web viewer (with --serve-web)")
    p.add_argument("--grpc-port", type=int, default=9877, help="port of the gRPC server (with --serve-web)")
    p.add_argument("--port", type=int, default=9876, help="port of the local viewer (with --spawn; a viewer already "
                   "listening there is reused)")
    p.add_argument("--until", type=float, default=None, metavar="SECONDS",
                   help="replay only up to this sim time (s): the viewer, which opens at the end of the data, "
                   "then shows that moment (e.g. the grasp)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def rerun_binary() -> str | None:
    """The ``rerun`` CLI of the installed rerun-sdk (beside this Python first, then on PATH)."""
    beside = Path(sys.executable).with_name("rerun")
    if beside.exists():
        return str(beside)
    return shutil.which("rerun")


def merge_rrds(parts: Sequence[Path], out: Path) -> None:
    """Merge several single-recording .rrd files into one with ``rerun rrd merge``."""
    binary = rerun_binary()
    if binary is None:
        raise MrgError("saving several files into one .rrd needs the `rerun` CLI (part of rerun-sdk); not found")
    proc = subprocess.run([binary, "rrd", "merge", *map(str, parts), "-o", str(out)],
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["unknown error"])[-1]
        raise MrgError(f"rerun rrd merge failed: {last}")


def _body(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    import rerun as rr
    from tqdm import tqdm

    from mrg_pipeline.replay.blueprint import make_blueprint
    from mrg_pipeline.replay.load import open_episode
    from mrg_pipeline.replay.log import make_recording, replay

    spawn = args.spawn or not (args.save or args.serve_web)
    if args.until is not None and not args.until >= 0:
        raise MrgError(f"--until {args.until}: must be a sim time >= 0 (seconds)")
    if args.save:
        out = Path(args.save)
        if out.is_dir():
            raise MrgError(f"--save {out}: is a directory")
        if not out.parent.exists():
            raise MrgError(f"--save {out}: folder {out.parent} does not exist")
    opened = []
    for name in args.files:
        reader, ctx = open_episode(name)  # RecordingError: one line, before anything is shown
        opened.append((reader, ctx))
        if ctx.partial:
            print(f"{PROG}: warning: {name} is partial ({ctx.problem}); replaying what it holds", file=sys.stderr)

    tmpdir = tempfile.TemporaryDirectory(prefix="mrg-replay-") if args.save and len(opened) > 1 else None
    parts: list[Path] = []
    server_uri: str | None = None
    keep_alive = []  # with --serve-web the first recording hosts the gRPC server: keep them all
    total = sum(ctx.total_messages for _, ctx in opened)
    blueprint = make_blueprint(opened[0][1], [ctx for _, ctx in opened[1:]], follow=args.until is not None)
    bar = tqdm(total=total, unit="msg", desc=PROG, disable=True if args.quiet else None, file=sys.stderr)
    try:
        for i, (reader, ctx) in enumerate(opened):
            rec = make_recording(ctx)
            sinks: list[object] = []
            if args.save:
                target = Path(tmpdir.name) / f"{i}.rrd" if tmpdir else Path(args.save)
                parts.append(target)
                sinks.append(rr.FileSink(str(target)))
            if args.serve_web:
                if server_uri is None:
                    server = rr.GrpcServerSink(port=args.grpc_port)
                    server_uri = server.uri
                    sinks.append(server)
                else:
                    sinks.append(rr.GrpcSink(server_uri))
            if spawn:
                if i == 0:
                    rec.spawn(port=args.port, connect=False)  # starts a viewer unless one is listening already
                sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{args.port}/proxy"))
            rec.set_sinks(*sinks)
            # Active, not only default: a viewer restores the blueprint it last showed for the
            # application id (persisted in its data folder across restarts) in preference to a
            # default one, so a layout saved by an older mrg-replay (e.g. views bound to a frame
            # that no longer exists: "No data available") would hide this one.
            rec.send_blueprint(blueprint, make_active=True, make_default=True)
            bar.set_postfix_str(Path(ctx.path).name)
            until_ns = None if args.until is None else round(args.until * 1e9)
            report = replay(reader, ctx, rec, on_message=lambda _m: bar.update(1), until_ns=until_ns)
            if args.serve_web:
                keep_alive.append(rec)
            else:
                rec.disconnect()
            for note in report.notes:
                if "partial" not in note and not note.startswith("not in this file"):
                    bar.write(f"{PROG}: {Path(ctx.path).name}: {note}", file=sys.stderr)
    except OSError as err:
        raise RecordingError(f"cannot write the replay: {err}") from err
    finally:
        bar.close()
    if tmpdir is not None:
        try:
            merge_rrds(parts, Path(args.save))
        finally:
            tmpdir.cleanup()
    if args.save:
        print(f"{PROG}: wrote {args.save} ({len(opened)} recording{'s' if len(opened) != 1 else ''})", file=sys.stderr)
    if args.serve_web:
        rr.serve_web_viewer(web_port=args.web_port, open_browser=False, connect_to=server_uri)
        print(f"{PROG}: serving {len(opened)} recording(s) at {server_uri} to the web viewer "
              f"(port {args.web_port or 9090}); Ctrl-C ends", file=sys.stderr)
        while True:
            time.sleep(3600)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point of ``mrg-replay``."""
    return run_main(PROG, _body, argv)


if __name__ == "__main__":
    sys.exit(main())
