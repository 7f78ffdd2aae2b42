"""Writing outputs whole or not at all.

Every output is written to a hidden temporary name in its own folder and renamed over the
final name when complete (``os.replace`` is atomic on one file system). A group of files
is staged the same way and renamed only when every one of them was written, so a failed or
interrupted run leaves the output folder as it was.

Two guards make that hold beyond errors:

- *Signals.* Ctrl-C, SIGTERM and SIGHUP are held back while the files are moved into
  place or their temporaries removed, and handled once that is done: an
  interrupt lands either before the commit (nothing changed) or after it (all changed),
  never in between; :data:`committed` says which for the message.
- *Other runs.* A group takes an exclusive lock on its folder (``flock`` on the folder
  itself, so no lock file is left) from its first temporary file to its commit; a second
  run writing into the same folder waits for it (up to ``LOCK_WAIT_S``) and then writes its
  own whole group, so the two never mix. Where ``flock`` is missing (Windows) there is no
  lock.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .errors import ExportError


def _prepare_dir(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"cannot create the output folder {folder}: {exc.strerror}; write somewhere else") from None
    if not os.access(folder, os.W_OK):
        raise ExportError(f"the output folder {folder} is not writable; write somewhere else")


#: Bytes of the final name kept in a temporary name (file names are at most 255 bytes).
_STEM_BYTES = 80


def temp_path_for(final: Path) -> Path:
    """A fresh hidden name beside ``final`` (same folder, so rename is atomic)."""
    _prepare_dir(final.parent)
    stem = final.stem.encode("utf-8")[:_STEM_BYTES].decode("utf-8", "ignore")
    try:
        # keep the final suffix: GDAL picks drivers and checks conformance by it
        fd, name = tempfile.mkstemp(prefix=f".{stem}.part-", suffix=final.suffix, dir=final.parent)
    except OSError as exc:
        raise ExportError(f"cannot write in {final.parent}: {exc.strerror}; write somewhere else") from None
    os.close(fd)
    os.unlink(name)
    return Path(name)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    with staged([Path(path)]) as (tmp,):
        tmp.write_text(text, encoding="utf-8")


def _remove(path: Path) -> None:
    """A temporary file and what SQLite (GeoPackage) may have left beside it."""
    for p in (path, Path(f"{path}-journal"), Path(f"{path}-wal"), Path(f"{path}-shm")):
        with contextlib.suppress(OSError):
            p.unlink()


#: Folders whose outputs this process has put in place (for an interrupt's message).
committed: list[Path] = []
#: How long a run waits for another writing into the same folder (s) before refusing.
LOCK_WAIT_S = 600.0
#: Signals held back while files are moved into place.
_HELD = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)
_locks: dict[Path, tuple[int, int]] = {}  # folder -> (fd, depth), re-entrant within a process


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Ctrl-C, SIGTERM and SIGHUP held back in this block and handed to their handlers after
    it (on the main thread, where Python runs signal handlers; elsewhere nothing is held).

    The handlers are swapped for one that notes the signal, rather than the signals masked:
    a mask holds only the thread that sets it, and the kernel hands a process's signal to
    any thread that does not block it (numpy's BLAS threads, GDAL's)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = {}
    for s in _HELD:
        with contextlib.suppress(ValueError, OSError):
            old[s] = signal.signal(s, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if got:
            handler = old.get(got[0], signal.SIG_DFL)
            if callable(handler):
                handler(got[0], None)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), got[0])


@contextlib.contextmanager
def folder_lock(folder: Path, wait_s: float | None = None) -> Iterator[None]:
    """An exclusive lock on ``folder`` against other runs; said on stderr while waiting."""
    try:
        import fcntl
    except ImportError:  # Windows: no flock
        yield
        return
    folder = Path(os.path.abspath(folder))
    held = _locks.get(folder)
    if held is not None:
        _locks[folder] = (held[0], held[1] + 1)
        try:
            yield
        finally:
            fd, depth = _locks[folder]
            _locks[folder] = (fd, depth - 1)
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        _acquire(fcntl, fd, folder, LOCK_WAIT_S if wait_s is None else wait_s)
        _locks[folder] = (fd, 1)
        try:
            yield
        finally:
            del _locks[folder]
    finally:
        os.close(fd)  # closing the folder releases the lock


def _acquire(fcntl: Any, fd: int, folder: Path, wait_s: float) -> None:
    deadline = time.monotonic() + wait_s
    said = False
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            pass
        except OSError:
            return  # a file system without locks (some network mounts): write unguarded
        if time.monotonic() >= deadline:
            raise ExportError(
                f"another run has been writing into {folder} for over {wait_s:g} s; "
                "wait for it to finish or write somewhere else"
            )
        if not said:
            print(f"flightplan: waiting for another run writing into {folder}", file=sys.stderr, flush=True)
            said = True
        time.sleep(0.1)


@contextlib.contextmanager
def staged(finals: list[Path], remove: list[Path] | tuple[()] = ()) -> Iterator[list[Path]]:
    """Yield temporary paths for ``finals``; on success put them all in place and delete
    ``remove`` (stale files of an earlier run), or change nothing at all.

    The commit is a transaction: files in the way are first moved aside, then the new ones
    renamed in; if any rename fails, the new files are taken out and the old ones put back.
    """
    finals = [Path(p) for p in finals]
    for f in finals:
        if f.is_dir():
            raise ExportError(
                f"cannot write {f}: a folder of that name is in the way; remove it or write somewhere else"
            )
    with contextlib.ExitStack() as locks:
        for folder in dict.fromkeys(f.parent for f in finals):
            _prepare_dir(folder)
            locks.enter_context(folder_lock(folder))
        temps = [temp_path_for(p) for p in finals]
        try:
            yield temps
            for t in temps:
                if not t.exists():
                    raise ExportError(f"internal: {t.name} was not written")
        except BaseException:
            with signals_held():
                for t in temps:
                    _remove(t)
            raise
        with signals_held():
            _commit(temps, finals, [Path(r) for r in remove if Path(r).is_file()])
            committed.extend(dict.fromkeys(f.parent for f in finals))


def _commit(temps: list[Path], finals: list[Path], remove: list[Path]) -> None:
    moved: list[tuple[Path, Path]] = []  # (final, its old content moved aside)
    placed: list[Path] = []
    try:
        for f in finals + remove:
            if f.exists():
                aside = temp_path_for(f)
                os.replace(f, aside)
                moved.append((f, aside))
        for t, f in zip(temps, finals):
            os.replace(t, f)
            placed.append(f)
    except BaseException as exc:  # an error, or an interrupt where signals cannot be held
        for f in placed:
            with contextlib.suppress(OSError):
                f.unlink()
        for f, aside in moved:
            with contextlib.suppress(OSError):
                os.replace(aside, f)
        for t in temps:
            _remove(t)
        if not isinstance(exc, (OSError, ExportError)):
            raise
        what = getattr(exc, "strerror", None) or str(exc)
        raise ExportError(f"cannot write the outputs into {finals[0].parent}: {what}; nothing was changed") from None
    for _, aside in moved:
        _remove(aside)
