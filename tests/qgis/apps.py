"""QGIS's own executables, the way a QGIS user runs the plugin: a fresh profile, the plugin
installed from its ZIP, ``qgis_process.bin`` headless and the desktop ``qgis.bin`` under
Xvfb, optionally with QGIS's pip hidden (a private mount namespace binds an empty folder over
it, as on a Debian QGIS without python3-pip).

Debian 12's ``/usr/bin/qgis_process`` wrapper passes ``--noversioncheck``, which
``qgis_process.bin`` 3.22 rejects: the ``.bin`` is called. Used by tests/test_qgis_apps.py
and, as ``python -m tests.qgis.apps suite``, by scripts/qgis-tests.sh.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
QGIS_PROCESS = os.environ.get("QGIS_PROCESS_BIN", "/usr/bin/qgis_process.bin")
QGIS_DESKTOP = os.environ.get("QGIS_DESKTOP_BIN", "/usr/bin/qgis.bin")
QGIS_PYTHON = os.environ.get("QGIS_PYTHON", "/usr/bin/python3")
BUILD = ROOT / "build" / "qgis"
HARNESS = Path(__file__).resolve().parent / "flightplan_tests"


def missing_tools() -> list[str]:
    """What of QGIS's executables and Xvfb is not on this machine."""
    need = {
        "qgis_process.bin (Debian: qgis)": QGIS_PROCESS,
        "qgis.bin (Debian: qgis)": QGIS_DESKTOP,
        "xvfb-run (Debian: xvfb)": shutil.which("xvfb-run") or "/usr/bin/xvfb-run",
    }
    return [k for k, v in need.items() if not os.access(v, os.X_OK)]


def qgis_python_version() -> str:
    r = subprocess.run(
        [QGIS_PYTHON, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
        capture_output=True,
        text=True,
        check=True,
    )
    return r.stdout.strip()


def plugin_zip() -> Path:
    """The plugin ZIP as users get it (scripts/build_plugin.py), built once per run."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    return build(BUILD / "dist" / "flightplan_qgis.zip")


def wheels_folder() -> Path:
    """The wheels 'Install dependencies' takes offline, for QGIS's Python, fetched by pip."""
    folder = BUILD / "wheels"
    reqs = ["shapely>=2,<3", "simplekml>=1.3", "defusedxml>=0.7"]
    stamp = folder / ".ok"
    if stamp.exists() and stamp.read_text() == "\n".join(reqs):
        return folder
    shutil.rmtree(folder, ignore_errors=True)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "download",
            "--disable-pip-version-check",
            "-q",
            "--only-binary",
            ":all:",
            "--no-deps",
            "--python-version",
            qgis_python_version(),
            "-d",
            str(folder),
        ]
        + reqs,
        check=True,
        capture_output=True,
        text=True,
    )
    stamp.write_text("\n".join(reqs))
    return folder


def fresh_profile(base: Path, plugins: tuple[str, ...] = ("flightplan_qgis",)) -> Path:
    """A new QGIS settings folder with the plugin ZIP unpacked into its default profile's
    plugin folder (what Plugins > Install from ZIP does) and the plugins enabled."""
    config = base / "qgis-config"
    shutil.rmtree(config, ignore_errors=True)
    folder = config / "profiles" / "default" / "python" / "plugins"
    folder.mkdir(parents=True)
    if "flightplan_qgis" in plugins:
        with zipfile.ZipFile(plugin_zip()) as z:
            z.extractall(folder)
    if "flightplan_tests" in plugins:
        shutil.copytree(HARNESS, folder / "flightplan_tests", ignore=shutil.ignore_patterns("__pycache__"))
    ini = config / "profiles" / "default" / "QGIS" / "QGIS3.ini"
    ini.parent.mkdir(parents=True)
    ini.write_text("[PythonPlugins]\n" + "".join(f"{p}=true\n" for p in plugins))
    return config


def _env(config: Path, extra: dict | None = None) -> dict:
    env = {
        "PATH": "/usr/bin:/bin",
        "HOME": str(config.parent / "home"),
        "QT_QPA_PLATFORM": "offscreen",
        "QGIS_CUSTOM_CONFIG_PATH": str(config),
        "XDG_RUNTIME_DIR": str(config.parent / "runtime"),
        "LANG": "C.UTF-8",
        "PYTHONDONTWRITEBYTECODE": "1",
    }
    if "CI" in os.environ:  # a skipped QGIS test fails under CI=true, inside QGIS too
        env["CI"] = os.environ["CI"]
    Path(env["HOME"]).mkdir(exist_ok=True)
    Path(env["XDG_RUNTIME_DIR"]).mkdir(mode=0o700, exist_ok=True)
    env.update(extra or {})
    return env


def pip_location() -> str:
    r = subprocess.run(
        [QGIS_PYTHON, "-c", "import os, pip; print(os.path.dirname(pip.__file__))"], capture_output=True, text=True
    )
    return r.stdout.strip() if r.returncode == 0 else ""


def can_hide_pip() -> str | None:
    """None when pip can be hidden here (a private mount namespace), else why not."""
    if not shutil.which("unshare"):
        return "unshare (util-linux) is missing"
    r = subprocess.run(["unshare", "--mount", "true"], capture_output=True, text=True)
    if r.returncode != 0:
        return "no private mount namespace here (unshare --mount needs root): " + r.stderr.strip()[-200:]
    return None


def _wrap(cmd: list[str], hide_pip: bool, base: Path) -> list[str]:
    if not hide_pip:
        return cmd
    pip = pip_location()
    empty = base / "no-pip"
    empty.mkdir(exist_ok=True)
    if not pip:  # QGIS's Python has no pip already
        return cmd
    script = (
        'mount --bind "$0" "$1" && ! "$2" -m pip --version >/dev/null 2>&1 || '
        '{ echo "cannot hide pip" >&2; exit 97; }; shift 2; exec "$@"'
    )
    return ["unshare", "--mount", "sh", "-c", script, str(empty), pip, QGIS_PYTHON] + cmd


def qgis_process(
    config: Path, args: list[str], hide_pip: bool = False, extra_env: dict | None = None, timeout: float = 900
) -> subprocess.CompletedProcess:
    """``qgis_process.bin ARGS`` in the profile; stdout and stderr captured."""
    cmd = _wrap([QGIS_PROCESS] + args, hide_pip, config.parent)
    return subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        env=_env(config, extra_env),
        timeout=timeout,
        stdin=subprocess.DEVNULL,
        cwd=config.parent,
    )


def run_algorithm(config: Path, alg: str, params: dict, hide_pip: bool = False) -> dict:
    """One algorithm through ``qgis_process.bin --json run``: its JSON (results, log), or an
    AssertionError with what QGIS printed."""
    args = ["--json", "run", alg, "--"] + [f"{k}={v}" for k, v in params.items()]
    r = qgis_process(config, args, hide_pip)
    text = r.stdout
    start = text.find("{")
    if r.returncode != 0 or start < 0:
        raise AssertionError(
            f"qgis_process.bin run {alg} exited {r.returncode}:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
        )
    return json.loads(text[start:])


def desktop(
    config: Path, script: Path, hide_pip: bool = False, extra_env: dict | None = None, timeout: float = 900
) -> subprocess.CompletedProcess:
    """The QGIS desktop under Xvfb, in the profile, running ``script`` at start-up (``--code``);
    the script writes its findings to a file and quits QGIS."""
    cmd = [
        "xvfb-run",
        "-a",
        "-s",
        "-screen 0 1600x1000x24",
        QGIS_DESKTOP,
        "--nologo",
        "--noversioncheck",
        "--code",
        str(script),
    ]
    env = _env(config, extra_env)
    env.pop("QT_QPA_PLATFORM")  # a real X display (Xvfb), as a user has
    return subprocess.run(
        _wrap(cmd, hide_pip, config.parent),
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
        cwd=config.parent,
    )


def suite(pytest_args: list[str]) -> int:
    """The in-process suite: tests/test_qgis_plugin.py run by pytest inside qgis_process.bin,
    in a fresh profile where the plugin came from its ZIP and its dependencies from 'Install
    dependencies' (the wheels folder). pytest itself comes from a private folder."""
    base = BUILD / "suite"
    shutil.rmtree(base, ignore_errors=True)
    base.mkdir(parents=True)
    config = fresh_profile(base, ("flightplan_qgis", "flightplan_tests"))
    res = run_algorithm(config, "flightplan:install_dependencies", {"WHEELS": wheels_folder()})
    print("Install dependencies:", res["results"]["FOLDER"])
    deps = BUILD / "pytest"
    stamp = deps / ".ok"
    reqs = ["pytest", "pluggy", "iniconfig", "packaging"]
    if not stamp.exists() or stamp.read_text() != " ".join(reqs):
        shutil.rmtree(deps, ignore_errors=True)
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "install",
                "-q",
                "--disable-pip-version-check",
                "--no-deps",
                "--only-binary",
                ":all:",
                "--target",
                str(deps),
            ]
            + reqs,
            check=True,
        )
        stamp.write_text(" ".join(reqs))
    env = {"PYTHONPATH": str(deps)}
    args = "|".join(["-q", "-rs"] + pytest_args)
    cmd = [QGIS_PROCESS, "run", "flightplan_tests:pytest", "--", f"ARGS={args}", f"ROOT={ROOT}"]
    print("Plugin tests inside", QGIS_PROCESS, flush=True)
    r = subprocess.run(cmd, env=_env(config, env), stdin=subprocess.DEVNULL, cwd=base, capture_output=True, text=True)
    sys.stdout.write(r.stdout)
    sys.stderr.write(
        "\n".join(
            line
            for line in r.stderr.splitlines()
            if "XDG_RUNTIME_DIR" not in line and "setapi() is deprecated" not in line
        )
    )
    exit_code = next(
        (int(float(line.split(":", 1)[1])) for line in r.stdout.splitlines() if line.startswith("EXIT:")), None
    )
    if r.returncode != 0 or exit_code is None:
        print(f"qgis_process.bin exited {r.returncode} (a crash of QGIS itself when negative)", file=sys.stderr)
        return 1
    return exit_code


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "suite":
        sys.exit(suite(sys.argv[2:]))
    print(__doc__)
    sys.exit(2)
