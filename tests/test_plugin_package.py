"""The plugin ZIP against the QGIS plugin repository's upload checks that need no network
(QGIS-Plugins-Website, plugins/validator.py): one top folder with a PEP 8 name, __init__.py and
metadata.txt with a [general] section, the required metadata, a LICENSE, a readable icon, no
.pyc, __pycache__ or .git, no path tricks, a sound zip under 25 MB, no slash in the author."""

import configparser
import sys
import zipfile

from tests.conftest import ROOT

#: The repository's required metadata; tracker and repository are checked below apart.
REQUIRED = ("name", "description", "version", "qgisMinimumVersion", "author", "email", "about")


def test_plugin_zip_passes_the_repository_checks(tmp_path):
    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    path = build(tmp_path / "flightplan_qgis.zip")
    assert path.stat().st_size < 25_000_000
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        assert z.testzip() is None
        tops = {n.split("/")[0] for n in names}
        assert tops == {"flightplan_qgis"} and "flightplan_qgis".isidentifier()
        for n in names:
            assert ".." not in n and not n.startswith("/") and not n.endswith(".pyc")
            assert not {"__MACOSX", ".git", "__pycache__"} & set(n.split("/"))
        assert {"flightplan_qgis/__init__.py", "flightplan_qgis/metadata.txt", "flightplan_qgis/LICENSE"} <= set(names)
        # the library whole, its data too (the camera database, the EGM96 grid)
        lib = ROOT / "flightplan_gis"
        carried = {
            "flightplan_qgis/lib/flightplan_gis/" + f.relative_to(lib).as_posix()
            for f in lib.rglob("*")
            if f.is_file() and "__pycache__" not in f.parts
        }
        assert carried <= set(names), sorted(carried - set(names))
        meta = configparser.ConfigParser()
        meta.optionxform = str
        meta.read_string(z.read("flightplan_qgis/metadata.txt").decode("utf-8"))
        general = dict(meta.items("general"))
        assert all(general.get(k, "").strip() for k in REQUIRED), [k for k in REQUIRED if not general.get(k)]
        assert "/" not in general["author"]
        assert z.read("flightplan_qgis/" + general["icon"]).startswith(b"<svg")
        assert "example.invalid" not in z.read("flightplan_qgis/metadata.txt").decode()  # no placeholder URLs
        assert "category" not in general  # "Analysis" is no category QGIS knows; Processing places the plugin
        assert b"MIT License" in z.read("flightplan_qgis/LICENSE")


def test_one_version_stated_once(tmp_path):
    """flightplan_gis.__version__ is the version: the wheel's (dynamic), the plugin ZIP's
    metadata (stamped at build) and the CHANGELOG's newest release heading."""
    import re

    import flightplan_gis

    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    v = flightplan_gis.__version__
    with zipfile.ZipFile(build(tmp_path / "p.zip")) as z:
        meta = configparser.ConfigParser()
        meta.read_string(z.read("flightplan_qgis/metadata.txt").decode())
    assert meta["general"]["version"] == v
    assert "version=dev" in (ROOT / "plugin" / "flightplan_qgis" / "metadata.txt").read_text()
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" in project["dynamic"] and "version" not in project
    releases = re.findall(r"^## (\d+\.\d+\.\d+) — (\d{4}-\d{2}-\d{2})$", (ROOT / "CHANGELOG.md").read_text(), re.M)
    assert releases and releases[0][0] == v


def test_on_a_python_older_than_the_librarys_the_plugin_says_so(monkeypatch):
    """QGIS 3.22 on Debian 11 runs Python 3.9; the library needs 3.11 (tomllib, StrEnum). The
    plugin loads there and says why it cannot run, instead of an ImportError at start-up."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("fp_plugin_init", ROOT / "plugin" / "flightplan_qgis" / "__init__.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(sys, "version_info", (3, 9, 2, "final", 0))
    plugin = mod.classFactory(object())
    assert isinstance(plugin, mod.PythonTooOld)
    assert "Python 3.11 or newer" in plugin.message and "Python 3.9.2" in plugin.message
    plugin.initGui()  # no QGIS here: the message is only logged where QGIS is, never raised
    plugin.unload()


def test_the_zip_carries_the_guide_as_the_plugins_help(tmp_path):
    """help/index.html and help/plugin.html, with plugin.html's anchors for each algorithm's
    Help; every relative link and image of the pages resolves inside the ZIP, anchors too."""
    import posixpath

    from tests.helpers import PageLinks

    sys.path.insert(0, str(ROOT / "scripts"))
    from build_plugin import build

    with zipfile.ZipFile(build(tmp_path / "flightplan_qgis.zip")) as z:
        names = set(z.namelist())
        pages = {
            n: PageLinks(z.read(n).decode("utf-8"))
            for n in names
            if n.startswith("flightplan_qgis/help/") and n.endswith(".html")
        }
        assert {"flightplan_qgis/help/index.html", "flightplan_qgis/help/plugin.html"} <= set(pages)
        anchors = {
            "plan-survey",
            "plan-corridor",
            "survey-options-table",
            "direct-georeferencing-budget",
            "check-flight-photos",
            "survey-report",
            "install-dependencies",
        }
        assert anchors <= pages["flightplan_qgis/help/plugin.html"].ids
        for name, page in pages.items():
            for ref in page.refs:
                if ref.startswith(("http://", "https://", "mailto:")):
                    continue
                target, _, anchor = ref.partition("#")
                path = posixpath.normpath(posixpath.join(posixpath.dirname(name), target)) if target else name
                assert path in names, f"{name}: {ref}"
                if anchor:
                    assert anchor in pages[path].ids, f"{name}: {ref}"
