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
from collections.abc import Iterator
from pathlib import Path

from .errors import ExportError


def _prepare_dir(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ExportError(f"cannot create output folder {folder}: {exc.strerror}; choose another ⟦out⟧") from None
    if not os.access(folder, os.W_OK):
        raise ExportError(f"output folder {folder} is not writable; choose another ⟦out⟧")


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
        raise ExportError(f"cannot write in {final.parent}: {exc.strerror}; choose another ⟦out⟧") from None
    os.close(fd)
    os.unlink(name)
    return Path(name)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    with staged([Path(path)]) as (tmp,):
        tmp.write_text(text, encoding="utf-8")


def _remove(path: Path) -> None:
    """A temporary file and what SQLite (GeoPackage) may have left beside it."""
    for p in (path, Path(f"{path}-journal"), Path(f"{path}-wal"), Path(f"{path}-shm")):
        with contextlib.suppress(OSError):
            p.unlink()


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
                f"cannot write {f}: a folder of that name is in the way; remove it or choose another ⟦out⟧"
            )
    temps = [temp_path_for(p) for p in finals]
    try:
        yield temps
        for t in temps:
            if not t.exists():
                raise ExportError(f"internal: {t.name} was not written")
    except BaseException:
        for t in temps:
            _remove(t)
        raise
    _commit(temps, finals, [Path(r) for r in remove if Path(r).is_file()])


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
    except (OSError, ExportError) as exc:
        for f in placed:
            with contextlib.suppress(OSError):
                f.unlink()
        for f, aside in moved:
            with contextlib.suppress(OSError):
                os.replace(aside, f)
        for t in temps:
            _remove(t)
        what = getattr(exc, "strerror", None) or str(exc)
        raise ExportError(f"cannot write the outputs into {finals[0].parent}: {what}; nothing was changed") from None
    for _, aside in moved:
        _remove(aside)
