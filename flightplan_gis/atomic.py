"""Writing outputs whole or not at all.

Every output is written to a hidden temporary name in its own folder and renamed over the
final name when complete (``os.replace`` is atomic on one file system). A group of files
is staged the same way and renamed only when every one of them was written, so a failed or
interrupted run leaves the output folder as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .errors import ExportError


def _prepare_dir(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"cannot create output folder {folder}: {exc.strerror}; choose another --out") from None
    if not os.access(folder, os.W_OK):
        raise ExportError(f"output folder {folder} is not writable; choose another --out")


def temp_path_for(final: Path) -> Path:
    """A fresh hidden name beside ``final`` (same folder, so rename is atomic)."""
    _prepare_dir(final.parent)
    try:
        # keep the final suffix: GDAL picks drivers and checks conformance by it
        fd, name = tempfile.mkstemp(prefix=f".{final.stem}.part-", suffix=final.suffix, dir=final.parent)
    except OSError as exc:
        raise ExportError(f"cannot write in {final.parent}: {exc.strerror}; choose another --out") from None
    os.close(fd)
    os.unlink(name)
    return Path(name)


def atomic_write_text(path, text: str) -> None:
    with staged([Path(path)]) as (tmp,):
        tmp.write_text(text, encoding="utf-8")


@contextlib.contextmanager
def staged(finals: list[Path]):
    """Yield temporary paths for ``finals``; rename them all into place on success only."""
    finals = [Path(p) for p in finals]
    temps = [temp_path_for(p) for p in finals]
    try:
        yield temps
        for t in temps:
            if not t.exists():
                raise ExportError(f"internal: {t.name} was not written")
    except BaseException:
        for t in temps:
            with contextlib.suppress(OSError):
                t.unlink()
        raise
    try:
        for t, f in zip(temps, finals):
            os.replace(t, f)
    except OSError as exc:
        for t in temps:
            with contextlib.suppress(OSError):
                t.unlink()
        raise ExportError(f"cannot write {f}: {exc.strerror}") from None
