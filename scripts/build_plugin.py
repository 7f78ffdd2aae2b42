"""Build dist/flightplan_qgis.zip: the QGIS plugin with the library inside (lib/).

Installable through QGIS's Plugins > Install from ZIP. The archive is deterministic: fixed
timestamps, sorted entries, no caches. It carries the guide's pages (docs/guide, built by
scripts/build_docs.py) as the plugin's help, in help/.
"""

import re
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def version() -> str:
    """The one version, ``flightplan_gis.__version__`` (read, not imported)."""
    text = (ROOT / "flightplan_gis" / "__init__.py").read_text(encoding="utf-8")
    return re.search(r'^__version__ = "([^"]+)"', text, re.M).group(1)


def stamped_metadata(text: str) -> str:
    """metadata.txt with the version stamped in (the source says version=dev)."""
    return re.sub(r"^version=.*$", f"version={version()}", text, count=1, flags=re.M)


def help_pages(folder: Path):
    """The guide's pages built into ``folder`` (scripts/build_docs.py), as the plugin's help/:
    each algorithm's Help opens its section of help/plugin.html."""
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_docs import build as build_docs

    pages = build_docs(folder)
    for p in sorted(pages.rglob("*")):
        if p.is_file():
            yield p, Path("flightplan_qgis") / "help" / p.relative_to(pages)


def files(help_folder: Path):
    plugin = ROOT / "plugin" / "flightplan_qgis"
    for p in sorted(plugin.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts:
            yield p, Path("flightplan_qgis") / p.relative_to(plugin)
    yield ROOT / "LICENSE", Path("flightplan_qgis") / "LICENSE"  # the plugin repository requires it
    yield ROOT / "CHANGELOG.md", Path("flightplan_qgis") / "CHANGELOG.md"
    yield ROOT / "README.md", Path("flightplan_qgis") / "README.md"
    yield from help_pages(help_folder)
    lib = ROOT / "flightplan_gis"
    for p in sorted(lib.rglob("*")):
        # the whole package, its data too (the camera database, the EGM96 grid), as the wheel has it
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
            yield p, Path("flightplan_qgis") / "lib" / "flightplan_gis" / p.relative_to(lib)


def build(out: Path) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".part")
    with tempfile.TemporaryDirectory() as pages, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for src, arc in files(Path(pages) / "help"):
            info = zipfile.ZipInfo(arc.as_posix(), date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            data = src.read_bytes()
            if arc.name == "metadata.txt" and arc.parent == Path("flightplan_qgis"):
                data = stamped_metadata(data.decode("utf-8")).encode("utf-8")
            z.writestr(info, data)
    tmp.replace(out)
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "dist" / "flightplan_qgis.zip"
    print(build(target))
