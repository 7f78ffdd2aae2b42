"""Installing wheels without pip.

A stock QGIS can have no pip (Debian's QGIS without python3-pip). A wheel is a zip file whose
top level is what goes on ``sys.path``, so the plugin installs one itself: it picks the newest
release that meets the requirement and that this interpreter can load (its tags: Python,
ABI, platform), checks the index's SHA-256, and unpacks it into the private folder. No code
of the wheel runs at install time (wheels have no install scripts), and an older copy of the
same distribution in the folder is removed first, file by file, from its RECORD.

The same choice is made for a folder of wheels (offline) and for the package index, whose
JSON "simple" API (PEP 691) lists a project's files with their hashes.

Nothing here imports QGIS: the index is read through a ``fetch(url) -> bytes`` the caller
gives (the plugin passes QGIS's own network access, so QGIS's proxy settings apply).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import platform
import re
import shutil
import sys
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from .i18n import tr

INDEX = "https://pypi.org/simple/"
_FINAL = re.compile(r"^\d+(\.\d+)*(\.post\d+)?$")
_REQ = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(.*)$")
_SPEC = re.compile(r"^(>=|<=|==|!=|>|<|~=)\s*([0-9][0-9.]*)$")


class WheelError(RuntimeError):
    """No wheel can be installed for a requirement (the message says why)."""


def canonical(name: str) -> str:
    """The project name as indexes and wheel file names compare it (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def version_key(version: str) -> tuple[int, ...] | None:
    """A final (or post) release as a tuple; pre-releases and dev builds are None (skipped)."""
    if not _FINAL.match(version):
        return None
    release = version.split(".post")[0]
    return tuple(int(p) for p in release.split("."))


def _cmp(a: tuple[int, ...], b: tuple[int, ...]) -> int:
    n = max(len(a), len(b))
    a, b = a + (0,) * (n - len(a)), b + (0,) * (n - len(b))
    return (a > b) - (a < b)


@dataclass(frozen=True)
class Requirement:
    name: str
    specs: tuple[tuple[str, tuple[int, ...]], ...]

    @classmethod
    def parse(cls, text: str) -> Requirement:
        m = _REQ.match(text)
        if not m:
            raise WheelError(f"cannot read the requirement {text!r}")
        specs = []
        for part in filter(None, (p.strip() for p in m.group(2).split(","))):
            s = _SPEC.match(part)
            if not s:
                raise WheelError(f"cannot read the version rule {part!r} of {text!r}")
            specs.append((s.group(1), tuple(int(x) for x in s.group(2).strip(".").split("."))))
        return cls(canonical(m.group(1)), tuple(specs))

    def admits(self, version: str) -> bool:
        v = version_key(version)
        if v is None:
            return False
        for op, want in self.specs:
            c = _cmp(v, want)
            ok = {
                ">=": c >= 0,
                "<=": c <= 0,
                ">": c > 0,
                "<": c < 0,
                "==": c == 0,
                "!=": c != 0,
                "~=": c >= 0 and _cmp(v[: len(want) - 1], want[:-1]) == 0,
            }[op]
            if not ok:
                return False
        return True


def _glibc() -> tuple[int, int] | None:
    try:
        text = os.confstr("CS_GNU_LIBC_VERSION") or ""
    except (AttributeError, ValueError, OSError):
        return None
    m = re.match(r"glibc (\d+)\.(\d+)", text)
    return (int(m.group(1)), int(m.group(2))) if m else None


def platform_tags() -> list[str]:
    """This machine's wheel platform tags, most specific first, and ``any``."""
    machine = platform.machine().lower()
    tags: list[str] = []
    if sys.platform.startswith("linux"):
        arch = {"amd64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
        glibc = _glibc()
        if glibc and glibc[0] == 2:
            for minor in range(glibc[1], 4, -1):
                tags.append(f"manylinux_2_{minor}_{arch}")
                legacy = {17: "manylinux2014", 12: "manylinux2010", 5: "manylinux1"}.get(minor)
                if legacy:
                    tags.append(f"{legacy}_{arch}")
        tags.append(f"linux_{arch}")
    elif sys.platform == "win32":
        tags.append({"amd64": "win_amd64", "x86_64": "win_amd64", "arm64": "win_arm64"}.get(machine, "win32"))
    elif sys.platform == "darwin":
        arch = "arm64" if machine == "arm64" else "x86_64"
        release = platform.mac_ver()[0] or "10.9"
        major, minor = (int(x) for x in (release.split(".") + ["0"])[:2])
        versions = [(m, 0) for m in range(major, 10, -1)] if major >= 11 else []
        versions += [(10, n) for n in range(minor if major == 10 else 16, 3, -1)]
        for ma, mi in versions:
            for a in (arch, "universal2") + (("intel", "universal") if arch == "x86_64" else ()):
                tags.append(f"macosx_{ma}_{mi}_{a}")
    tags.append("any")
    return tags


def supported_tags() -> list[tuple[str, str, str]]:
    """(python, abi, platform) triples this interpreter loads, best first (as pip orders them)."""
    major, minor = sys.version_info[:2]
    impl = "cp" if sys.implementation.name == "cpython" else sys.implementation.name[:2]
    own = f"{impl}{major}{minor}"
    abi = own + ("d" if hasattr(sys, "gettotalrefcount") else "")
    plats = platform_tags()
    native = [p for p in plats if p != "any"]
    out = [(own, abi, p) for p in native]
    if impl == "cp":
        out += [(f"cp{major}{m}", "abi3", p) for m in range(minor, 1, -1) for p in native]
    out += [(own, "none", p) for p in native]
    out += [(f"py{major}{minor}", "none", p) for p in native] + [(f"py{major}", "none", p) for p in native]
    for py in (own, f"py{major}{minor}", f"py{major}") + tuple(f"py{major}{m}" for m in range(minor - 1, -1, -1)):
        out.append((py, "none", "any"))
    return out


@dataclass(frozen=True)
class WheelName:
    filename: str
    name: str
    version: str
    tags: frozenset[tuple[str, str, str]]

    @classmethod
    def parse(cls, filename: str) -> WheelName | None:
        if not filename.endswith(".whl"):
            return None
        parts = filename[:-4].split("-")
        if len(parts) not in (5, 6):
            return None
        name, version, py, abi, plat = parts[0], parts[1], parts[-3], parts[-2], parts[-1]
        tags = frozenset((p, a, q) for p in py.split(".") for a in abi.split(".") for q in plat.split("."))
        return cls(filename, canonical(name), version, tags)

    def rank(self, supported: list[tuple[str, str, str]]) -> int | None:
        """The place of its best tag among ``supported`` (lower is better); None: not loadable here."""
        places = [i for i, t in enumerate(supported) if t in self.tags]
        return min(places) if places else None


@dataclass(frozen=True)
class Candidate:
    wheel: WheelName
    location: str  # a path or a URL
    sha256: str | None = None


def best(
    req: Requirement,
    candidates: Iterable[Candidate],
    supported: list[tuple[str, str, str]] | None = None,
) -> Candidate:
    """The newest release admitted by ``req`` with a wheel this interpreter loads, and of that
    release its best-tagged wheel."""
    supported = supported if supported is not None else supported_tags()
    fits = []
    seen = []
    for c in candidates:
        if c.wheel.name != req.name:
            continue
        seen.append(c.wheel.filename)
        key = version_key(c.wheel.version)
        rank = c.wheel.rank(supported)
        if key is None or rank is None or not req.admits(c.wheel.version):
            continue
        fits.append((key, -rank, c))
    if not fits:
        why = (
            f"{len(seen)} wheel(s) of {req.name}, none for this Python ({supported[0][0]}, {supported[0][2]})"
            if seen
            else f"no wheel of {req.name}"
        )
        raise WheelError(f"cannot install {req.name}: {why} within the versions wanted")
    fits.sort(key=lambda f: (f[0], f[1]))
    return fits[-1][2]


def from_folder(folder: str) -> list[Candidate]:
    return [
        Candidate(w, os.path.join(folder, f))
        for f in sorted(os.listdir(folder))
        if (w := WheelName.parse(f)) is not None
    ]


def from_index(name: str, fetch: Callable[[str], bytes], index: str = INDEX) -> list[Candidate]:
    """A project's wheels as the index's JSON simple API lists them (yanked files left out)."""
    url = index.rstrip("/") + "/" + canonical(name) + "/"
    try:
        page = json.loads(fetch(url).decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise WheelError(f"the package index's page {url} is not the JSON simple API ({exc})") from None
    out = []
    for f in page.get("files", []):
        w = WheelName.parse(f.get("filename", ""))
        if w is None or f.get("yanked"):
            continue
        out.append(Candidate(w, f["url"], (f.get("hashes") or {}).get("sha256")))
    return out


def _remove_installed(target: str, name: str) -> None:
    """Remove an installed copy of distribution ``name`` from ``target`` (files from RECORD)."""
    for entry in os.listdir(target):
        if not entry.endswith(".dist-info") or canonical(entry[:-10].rsplit("-", 1)[0]) != name:
            continue
        info = os.path.join(target, entry)
        record = os.path.join(info, "RECORD")
        tops = set()
        if os.path.isfile(record):
            with open(record, encoding="utf-8") as fh:
                for line in fh:
                    rel = line.rsplit(",", 2)[0].strip()
                    if not rel or rel.startswith(("/", "..")):
                        continue
                    tops.add(rel.replace("\\", "/").split("/")[0])
        for top in tops:
            path = os.path.join(target, top)
            if os.path.isdir(path):
                shutil.rmtree(path, ignore_errors=True)
            elif os.path.isfile(path):
                os.remove(path)
        shutil.rmtree(info, ignore_errors=True)


def unpack(data: bytes, wheel: WheelName, target: str) -> None:
    """Unpack a wheel's bytes into ``target``: its top level, and its ``.data`` purelib and
    platlib parts; scripts and headers are not needed on sys.path and are left out."""
    os.makedirs(target, exist_ok=True)
    _remove_installed(target, wheel.name)
    real_target = os.path.realpath(target)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        for info in z.infolist():
            name = info.filename
            if info.is_dir():
                continue
            parts = name.split("/")
            if parts[0].endswith(".data"):
                if len(parts) < 3 or parts[1] not in ("purelib", "platlib"):
                    continue
                parts = parts[2:]
            dest = os.path.realpath(os.path.join(target, *parts))
            if not dest.startswith(real_target + os.sep):
                raise WheelError(f"{wheel.filename} holds a path outside its folder: {name}")
            os.makedirs(os.path.dirname(dest), exist_ok=True)
            with z.open(info) as src, open(dest, "wb") as out:
                shutil.copyfileobj(src, out)
            mode = (info.external_attr >> 16) & 0o777
            if mode & 0o111:
                os.chmod(dest, 0o755)
        info_dir = next((n.split("/")[0] for n in z.namelist() if n.split("/")[0].endswith(".dist-info")), None)
    if info_dir:
        with open(os.path.join(target, info_dir, "INSTALLER"), "w", encoding="utf-8") as fh:
            fh.write("flightplan_qgis\n")


def install(
    requirements: Iterable[str],
    target: str,
    wheels: str | None = None,
    fetch: Callable[[str], bytes] | None = None,
    log: Callable[[str], None] = print,
    index: str = INDEX,
) -> list[str]:
    """Install each requirement's best wheel into ``target``, from the folder ``wheels`` or,
    without one, from the package index through ``fetch``. Returns the wheels' file names."""
    if wheels is None and fetch is None:
        raise WheelError("give a folder of wheels or a way to reach the package index")
    done = []
    local = from_folder(wheels) if wheels else None
    for text in requirements:
        req = Requirement.parse(text)
        cands = local if local is not None else from_index(req.name, fetch, index)  # type: ignore[arg-type]
        choice = best(req, cands)
        name = choice.wheel.filename
        if wheels:
            log(tr("Installing {wheel} from the folder {folder}").format(wheel=name, folder=wheels))
        else:
            log(tr("Installing {wheel} from the package index").format(wheel=name))
        if local is not None:
            with open(choice.location, "rb") as fh:
                data = fh.read()
        else:
            data = fetch(choice.location)  # type: ignore[misc]
        if choice.sha256 and hashlib.sha256(data).hexdigest() != choice.sha256:
            raise WheelError(f"{choice.wheel.filename}: the download's SHA-256 is not the index's; try again")
        unpack(data, choice.wheel, target)
        done.append(choice.wheel.filename)
    return done
