"""The ``flightplan`` command: the parser of every command, and ``main``.

Every user error is one line on stderr and exit code 2, with no traceback.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from types import FrameType
from typing import NoReturn

from .. import __version__
from ..errors import FlightPlanError
from . import cameras, check, compare, georef, options, plan
from .args import EXIT_USAGE, Parser


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="flightplan", description="Photogrammetric flight planning for UAV surveys.")
    p.add_argument("--version", action="version", version=f"flightplan {__version__}")
    p.add_argument("--cameras", action="append", metavar="FILE", help="extra camera file (TOML); repeatable")
    sub = p.add_subparsers(dest="command", parser_class=Parser)

    for command in (cameras, options, georef, plan, compare, check):
        if hasattr(command, "add_commands"):
            command.add_commands(sub)
        else:
            command.add_command(sub)
    return p


#: Options whose values are coordinates that may start with a minus sign (southern or
#: western hemispheres): "--home -32.9,151.7" is read as "--home=-32.9,151.7".
_COORD_OPTIONS = ("--corners", "--home", "--centreline")


def _join_negative_values(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _COORD_OPTIONS and i + 1 < len(argv) and re.match(r"^-\d", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _refuse_extra(args: argparse.Namespace, extra: list[str]) -> None:
    """Arguments no option took, said in the words of the command they were given to."""
    from pathlib import Path

    from ..area_files import READABLE

    cmd = getattr(args, "command", None)
    prog = f"flightplan {cmd}" if cmd else "flightplan"
    files = [x for x in extra if Path(x).suffix.lower() in READABLE]
    if cmd in ("options", "check") and files:
        raise FlightPlanError(f"{prog} takes the survey area as --area FILE, not as a bare argument: --area {files[0]}")
    raise FlightPlanError(f"{prog}: unrecognized arguments: {' '.join(extra)} (see {prog} --help)")


def _terminate(signum: int, frame: FrameType | None) -> NoReturn:
    raise KeyboardInterrupt  # unwinds through the staged outputs, which remove their temporary files


def _interrupt_again(unraisable: sys.UnraisableHookArgs) -> None:
    """``sys.unraisablehook``: an interrupt that landed in code whose exceptions Python only
    prints (a weakref's callback, a ``__del__``, as an import's module lock has) is handed to
    the main thread again, to be raised where the run can unwind, not lost with a traceback."""
    import _thread
    import contextlib
    import threading

    if issubclass(unraisable.exc_type, KeyboardInterrupt):
        # from another thread, a moment later: raised here, it would be lost again in this hook
        with contextlib.suppress(RuntimeError):  # no new thread once the interpreter is ending
            threading.Timer(0.01, _thread.interrupt_main).start()
        return
    sys.__unraisablehook__(unraisable)


def _install_interrupts() -> None:
    """SIGTERM and SIGHUP unwind as Ctrl-C does; none of them is lost inside a callback."""
    import signal

    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _terminate)
    if hasattr(signal, "SIGHUP"):  # the terminal closed
        signal.signal(signal.SIGHUP, _terminate)
    sys.unraisablehook = _interrupt_again


def main(argv: Sequence[str] | None = None) -> int:

    from ..atomic import committed

    committed.clear()
    parser = build_parser()
    if argv is None:  # the command itself, not a caller's main(argv)
        _install_interrupts()
    try:
        argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
        args, extra = parser.parse_known_args(argv)
        if extra:
            _refuse_extra(args, extra)
        if getattr(args, "command", None) is None:
            parser.print_help()
            return EXIT_USAGE
        code: int = args.func(args) or 0
        return code
    except FlightPlanError as exc:
        print(f"flightplan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # the reader of our output left (``| head``): not an error of the run
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 0
    except OSError as exc:  # a full disk, a vanished folder: the run wrote nothing
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"flightplan: error: cannot write{where}: {exc.strerror or exc}; nothing was written", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        if committed:
            where = ", ".join(str(f) for f in dict.fromkeys(committed))
            print(f"flightplan: interrupted after the outputs were written whole into {where}", file=sys.stderr)
        else:
            print("flightplan: interrupted; no output was written (earlier outputs are as they were)", file=sys.stderr)
        return 130
