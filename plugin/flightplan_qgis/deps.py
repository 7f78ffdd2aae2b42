"""The Python packages the plugin needs beside QGIS, and their private folder.

Inside QGIS the plugin reads and writes through QGIS and plans with the flightplan_gis core,
which needs numpy, pyproj and shapely >= 2 (simplekml only for KML/KMZ mission files). A stock
QGIS has numpy and pyproj; Debian 12's shapely is 1.8, and ``pip install --user`` is refused
there (externally managed). So the missing packages go, with pip's ``--target``, into a folder
of the QGIS profile (``<profile>/python/flightplan_deps``) that is put on ``sys.path``; numpy
is never installed there (``--no-deps``), so nothing of QGIS's own is shadowed.
"""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys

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


def _usable(name: str) -> bool:
    try:
        mod = importlib.import_module(name)
    except Exception:
        return False
    if name == "shapely":
        return int(str(getattr(mod, "__version__", "0")).split(".")[0]) >= 2
    return True


def missing(names=None) -> list[str]:
    """The pip requirements of the packages that cannot be imported (or are too old)."""
    return [PACKAGES[n][0] for n in (REQUIRED if names is None else names) if not _usable(n)]


def python_executable() -> str:
    """QGIS's own Python interpreter (inside QGIS ``sys.executable`` can be QGIS itself)."""
    exe = sys.executable or ""
    if os.path.basename(exe).lower().startswith("python"):
        return exe
    for cand in (os.path.join(sys.exec_prefix, "bin", "python3"), os.path.join(sys.exec_prefix, "python.exe"),
                 os.path.join(sys.exec_prefix, "python3.exe"), shutil.which("python3") or ""):
        if cand and os.path.exists(cand):
            return cand
    return "python3"


def pip_command(requirements, wheels: str | None = None) -> list[str]:
    """The pip command that installs ``requirements`` into the private folder, from PyPI or
    from a folder of wheels (offline)."""
    cmd = [python_executable(), "-m", "pip", "install", "--disable-pip-version-check", "--no-input", "--upgrade",
           "--no-deps", "--target", target_dir()]
    if wheels:
        cmd += ["--no-index", "--find-links", wheels]
    return cmd + list(requirements)


def offline_commands(requirements) -> str:
    """What to run on a machine with internet, and then here, to install without it."""
    py = f"{sys.version_info.major}.{sys.version_info.minor}"
    reqs = " ".join(f'"{r}"' for r in requirements)
    return (f"on a machine with internet: python3 -m pip download --only-binary=:all: --no-deps "
            f"--python-version {py} --platform <this machine's platform, e.g. manylinux2014_x86_64 or win_amd64> "
            f"-d flightplan_wheels {reqs}; copy the folder here and give it as the wheels folder of "
            "'Install dependencies' (or run: " + " ".join(pip_command(requirements, "flightplan_wheels")) + ")")


def install(requirements, wheels: str | None = None, log=print) -> None:
    """Install into the private folder and make it importable now (no restart)."""
    os.makedirs(target_dir(), exist_ok=True)
    cmd = pip_command(requirements, wheels)
    log("Running: " + " ".join(cmd))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_USER", "VIRTUAL_ENV")}
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL)
    for line in (r.stdout + r.stderr).splitlines()[-15:]:
        log(line)
    if r.returncode != 0:
        raise RuntimeError("pip could not install " + ", ".join(requirements) + "; offline: "
                           + offline_commands(requirements))
    for name in list(sys.modules):  # a too-old shapely imported earlier must not linger
        if name == "shapely" or name.startswith("shapely."):
            del sys.modules[name]
    add_to_path()


def install_hint(names) -> str:
    return (
        "Flight Plan GIS needs these Python packages in QGIS's Python: " + ", ".join(names)
        + ". Run Processing > Flight Plan GIS > Install dependencies: it installs them into a folder of "
        "your QGIS profile (nothing of QGIS's own is replaced), then every algorithm appears."
    )
