"""The Python packages the plugin needs beside QGIS: their private folder, how they are
imported into QGIS's process, and how they are installed.

Inside QGIS the plugin reads and writes through QGIS and plans with the flightplan_gis core,
which needs numpy, pyproj and shapely >= 2 (simplekml only for KML/KMZ mission files). A stock
QGIS has numpy and pyproj; Debian 12's shapely is 1.8, and ``pip install --user`` is refused
there (externally managed). So the missing packages go into a folder of the QGIS profile
(``<profile>/python/flightplan_deps``) that is put on ``sys.path``; numpy is never installed
there, so nothing of QGIS's own is shadowed.

Why the compiled packages are imported with ``RTLD_DEEPBIND`` on Linux
----------------------------------------------------------------------
``qgis.bin`` and ``qgis_process.bin`` link QGIS's GEOS, PROJ, libtiff, libjpeg… and on Linux
the dynamic linker puts every library of the executable into one *global* symbol scope, which
is searched before a library's own dependencies. The shapely wheel bundles its own GEOS
(``shapely.libs/libgeos_c-<hash>.so``; the pyproj wheel its own PROJ, Pillow its own libtiff):
the file names differ but the symbols are the same, so the bundled ``libgeos_c`` calls half into
its own GEOS and half into QGIS's (of another version), and the desktop aborts
(``free(): invalid size``) on the first plan. ``RTLD_DEEPBIND`` makes a library look up its
symbols in itself and its own dependencies *before* the global scope, so the wheel's copy binds
to the wheel's GEOS, whatever GEOS QGIS has (3.10 to 3.13 in the QGIS builds in use). Every
compiled module of the package is imported inside that window (with ``RTLD_NOW``, so no symbol
is bound later, outside it); numpy, which these packages share with QGIS, is imported first
under the normal flags. This holds wherever QGIS runs on glibc (Debian/Ubuntu packages, QGIS's
own Linux builds, Flatpak, conda). On Windows (OSGeo4W) a DLL's imports are bound to the DLL
file they name, and the wheels' bundled DLLs have mangled names (delvewheel); on macOS every
symbol is bound to the library it came from (two-level namespace), and the bundled libraries
have their own install names (delocate): there the two copies never meet, and nothing is
needed. Where the dynamic linker has no ``RTLD_DEEPBIND`` (musl) and QGIS's copy of the
library is loaded, the package is refused with the reason instead of crashing QGIS.

A child process for the planning core would also keep the copies apart, but it needs a
Python executable QGIS does not always have (the macOS bundle, OSGeo4W's launchers), and
every plan's stations and footprints would cross a pipe; one flag on import costs nothing.

Installing
----------
With pip (``<QGIS's python> -m pip install --target <folder> --no-deps``), which honours the
user's pip configuration; where QGIS's Python has no pip, the plugin's own wheel installer
(:mod:`wheels`) takes the wheels from the package index over QGIS's own network access (its
proxy settings) or from a folder of wheels.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.machinery
import importlib.util
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Collection, Iterable
from types import ModuleType

from .i18n import tr

#: import name -> (pip requirement, needed for what)
PACKAGES = {
    "numpy": ("numpy", "planning"),
    "pyproj": ("pyproj>=3.3", "planning"),
    "shapely": ("shapely>=2,<3", "planning"),
    "simplekml": ("simplekml>=1.3", "KML and KMZ mission files"),
    "PIL": ("pillow", "the photo check (EXIF)"),
    "defusedxml": ("defusedxml>=0.7", "the photo check (DJI's XMP)"),
}
PHOTO_CHECK = ("PIL", "defusedxml")
REQUIRED = ("numpy", "pyproj", "shapely")
#: compiled packages that bundle a library QGIS also links, and that library's file name stem
BUNDLING = {"shapely": "libgeos", "pyproj": "libproj", "PIL": "libtiff"}

#: why a package could not be used, by import name (for the messages)
problems: dict[str, str] = {}


def target_dir() -> str:
    """The private package folder in the active QGIS profile."""
    from qgis.core import QgsApplication

    return os.path.join(QgsApplication.qgisSettingsDirPath(), "python", "flightplan_deps")


def add_to_path() -> None:
    """Put the private folder first on sys.path (it holds only what QGIS lacks)."""
    try:
        folder = target_dir()
    except Exception:  # not inside QGIS
        return
    if os.path.isdir(folder) and folder not in sys.path:
        sys.path.insert(0, folder)
        importlib.invalidate_caches()


def _loaded_libraries() -> list[str]:
    """The shared libraries mapped into this process (Linux)."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
            return sorted({line.split()[-1] for line in fh if "/" in line and ".so" in line})
    except OSError:
        return []


def _extension_modules(package: ModuleType) -> list[str]:
    """The dotted names of a package's compiled modules (every ``.so``/``.pyd`` under it)."""
    root = os.path.dirname(getattr(package, "__file__", "") or "")
    if not root:
        return []
    names = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d not in ("tests", "__pycache__")]
        for f in files:
            for suffix in importlib.machinery.EXTENSION_SUFFIXES:
                if f.endswith(suffix):
                    rel = os.path.relpath(os.path.join(folder, f[: -len(suffix)]), os.path.dirname(root))
                    names.append(rel.replace(os.sep, "."))
                    break
    return sorted(names)


def isolated_import(name: str) -> ModuleType:
    """Import a compiled package so that the libraries it bundles bind to themselves, not to
    QGIS's copies of them (see the module's text); returns the module."""
    if name in sys.modules:
        return sys.modules[name]
    deepbind = getattr(os, "RTLD_DEEPBIND", None)
    if not sys.platform.startswith("linux") or name not in BUNDLING:
        return importlib.import_module(name)
    import numpy  # noqa: F401  - QGIS's own, shared with QGIS: under the normal flags

    if deepbind is None:
        stem = BUNDLING[name]
        foreign = [
            p
            for p in _loaded_libraries()
            if os.path.basename(p).startswith(stem + ".") or os.path.basename(p).startswith(stem + "_c.")
        ]
        spec = importlib.util.find_spec(name)
        bundled = (
            spec is not None
            and spec.origin
            and os.path.isdir(os.path.join(os.path.dirname(os.path.dirname(spec.origin)), f"{name}.libs"))
        )
        if foreign and bundled:
            raise ImportError(
                f"{name} bundles its own {stem} and QGIS has loaded {foreign[0]}; this system's "
                "dynamic linker cannot keep them apart (no RTLD_DEEPBIND): install QGIS's own "
                f"python3-{name.lower()} package instead"
            )
        return importlib.import_module(name)
    old = sys.getdlopenflags()
    sys.setdlopenflags(os.RTLD_NOW | deepbind)
    try:
        module = importlib.import_module(name)
        for sub in _extension_modules(module):
            # an optional accelerator that does not load is one the package itself skips
            with contextlib.suppress(ImportError):
                importlib.import_module(sub)
    finally:
        sys.setdlopenflags(old)
    return module


def _usable(name: str) -> bool:
    try:
        mod = isolated_import(name)
    except ModuleNotFoundError:
        return False
    except Exception as exc:  # a broken or refused copy: say why in the hint
        problems[name] = str(exc)
        return False
    problems.pop(name, None)
    if name == "shapely":
        return int(str(getattr(mod, "__version__", "0")).split(".")[0]) >= 2
    return True


def missing(names: Iterable[str] | None = None) -> list[str]:
    """The pip requirements of the packages that cannot be imported (or are too old)."""
    return [PACKAGES[n][0] for n in (REQUIRED if names is None else names) if not _usable(n)]


def python_executable() -> str:
    """QGIS's own Python interpreter. Inside QGIS ``sys.executable`` is not to be trusted: it
    can be QGIS itself (Windows, macOS) or, on Linux, whatever ``python3`` comes first on PATH
    (a pyenv or conda one, of another Python); the interpreter beside QGIS's Python library
    (``sys.exec_prefix``) is the one whose wheels load here."""
    major, minor = sys.version_info[:2]
    if sys.platform == "win32":
        cands = [os.path.join(sys.exec_prefix, n) for n in ("python.exe", "python3.exe")]
    else:
        cands = [os.path.join(sys.exec_prefix, "bin", n) for n in (f"python{major}.{minor}", f"python{major}")]
    exe = sys.executable or ""
    if os.path.basename(exe).lower().startswith("python"):
        cands.append(exe)
    for cand in cands:
        if cand and os.path.isfile(cand):
            return cand
    return shutil.which(f"python{major}.{minor}") or shutil.which("python3") or "python3"


def _clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_USER", "VIRTUAL_ENV")}


def has_pip() -> bool:
    """Whether QGIS's Python can run pip (``python -m pip --version`` succeeds)."""
    try:
        r = subprocess.run(
            [python_executable(), "-m", "pip", "--version"],
            capture_output=True,
            text=True,
            env=_clean_env(),
            stdin=subprocess.DEVNULL,
            timeout=60,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return r.returncode == 0


def pip_command(requirements: Iterable[str], wheels: str | None = None) -> list[str]:
    """The pip command that installs ``requirements`` into the private folder, from PyPI or
    from a folder of wheels (offline)."""
    cmd = [
        python_executable(),
        "-m",
        "pip",
        "install",
        "--disable-pip-version-check",
        "--no-input",
        "--upgrade",
        "--no-deps",
        "--target",
        target_dir(),
    ]
    if wheels:
        cmd += ["--no-index", "--find-links", wheels]
    return cmd + list(requirements)


def offline_hint(requirements: Iterable[str]) -> str:
    """How to install without internet: wheels downloaded elsewhere, given as the folder."""
    py = f"{sys.version_info.major}.{sys.version_info.minor}"
    reqs = " ".join(f'"{r}"' for r in requirements)
    return tr(
        "without internet here: on a machine with internet run python3 -m pip download --only-binary=:all: "
        "--no-deps --python-version {py} --platform <this machine's, e.g. manylinux2014_x86_64 or win_amd64> "
        "-d flightplan_wheels {requirements}, copy the folder here and give it as the wheels folder of "
        "'Install dependencies'"
    ).format(py=py, requirements=reqs)


def qgis_fetch(url: str) -> bytes:
    """GET through QGIS's own network access (its proxy and SSL settings)."""
    from qgis.core import QgsBlockingNetworkRequest
    from qgis.PyQt.QtCore import QUrl
    from qgis.PyQt.QtNetwork import QNetworkRequest

    request = QNetworkRequest(QUrl(url))
    request.setRawHeader(b"Accept", b"application/vnd.pypi.simple.v1+json")
    blocking = QgsBlockingNetworkRequest()
    if blocking.get(request, forceRefresh=True) != QgsBlockingNetworkRequest.ErrorCode.NoError:
        raise RuntimeError(tr("cannot download {url}: {error}").format(url=url, error=blocking.errorMessage()))
    return bytes(blocking.reply().content())


def _forget(names: Collection[str]) -> None:
    """A too-old copy imported earlier must not linger once a new one is installed."""
    for mod in list(sys.modules):
        if any(mod == n or mod.startswith(n + ".") for n in names):
            del sys.modules[mod]


def install(
    requirements: Iterable[str],
    wheels: str | None = None,
    log: Callable[[str], None] = print,
    use_pip: bool | None = None,
) -> str:
    """Install into the private folder and make it importable now (no restart). Returns how:
    "pip", or "wheels" (the plugin's own installer, where QGIS's Python has no pip)."""
    from . import wheels as wheel_installer

    target = target_dir()
    os.makedirs(target, exist_ok=True)
    requirements = list(requirements)
    if use_pip is None:
        use_pip = has_pip()
    if use_pip:
        cmd = pip_command(requirements, wheels)
        log(tr("Running: {command}").format(command=" ".join(cmd)))
        r = subprocess.run(cmd, capture_output=True, text=True, env=_clean_env(), stdin=subprocess.DEVNULL)
        for line in (r.stdout + r.stderr).splitlines()[-15:]:
            log(line)
        if r.returncode != 0:
            raise RuntimeError(
                tr("pip could not install {packages}; {hint}").format(
                    packages=", ".join(requirements), hint=offline_hint(requirements)
                )
            )
        how = "pip"
    else:
        log(tr("QGIS's Python has no pip: installing the wheels with the plugin's own installer"))
        try:
            wheel_installer.install(requirements, target, wheels=wheels, fetch=None if wheels else qgis_fetch, log=log)
        except (wheel_installer.WheelError, RuntimeError, OSError) as exc:
            raise RuntimeError(f"{exc}; " + offline_hint(requirements)) from None
        how = "wheels"
    _forget([name for name, (req, _) in PACKAGES.items() if req in requirements])
    add_to_path()
    importlib.invalidate_caches()
    return how


def install_hint(names: Collection[str]) -> str:
    why = "; ".join(f"{n}: {problems[n]}" for n in problems if PACKAGES.get(n, ("",))[0] in names)
    return tr(
        "Flight Plan GIS needs these Python packages in QGIS's Python: {packages}. Run Processing > Flight Plan "
        "GIS > Install dependencies: it installs them into a folder of your QGIS profile (nothing of QGIS's own "
        "is replaced), then every algorithm appears."
    ).format(packages=", ".join(names)) + (f" ({why})" if why else "")
