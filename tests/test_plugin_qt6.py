"""The plugin's source, read without QGIS: every label and message it writes goes through
``tr()`` (so a translation can reach it and pylupdate can extract it), and nothing in it ties
the plugin to Qt5 (QGIS 4 runs on Qt6): metadata.txt declares Qt6 support, Qt comes only
through ``qgis.PyQt``, no ``exec_()``, and ``QVariant`` types only in compat.py, which picks
each enum's spelling for the running QGIS. Every Qt name it uses is looked up in PyQt6 itself
(from PyPI, in build/qt6). Inside QGIS, tests/test_qgis_plugin.py checks the enums' spellings
against QGIS itself."""

import ast
import configparser
import re
from pathlib import Path

import pytest

PLUGIN = Path(__file__).resolve().parent.parent / "plugin" / "flightplan_qgis"
MODULES = sorted(PLUGIN.glob("*.py"))

#: methods whose return value the user reads
SHOWN_RETURNS = ("displayName", "group", "shortHelpString", "name_shown")
#: calls of a feedback (or of the plugin's log) whose first argument the user reads
FEEDBACK = ("pushInfo", "pushWarning", "reportError", "setProgressText", "pushCommandInfo", "pushConsoleInfo")


def _callee(call: ast.Call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def _bare(node) -> bool:
    """Whether ``node`` is text written here and shown untranslated: a string literal, an
    f-string, a sum with one of them, or a literal's ``.format()`` (``tr("...").format()`` is
    translated; a name or another call is someone else's text)."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str)
    if isinstance(node, ast.JoinedStr):
        return True
    if isinstance(node, ast.BinOp):
        return _bare(node.left) or _bare(node.right)
    if isinstance(node, ast.IfExp):
        return _bare(node.body) or _bare(node.orelse)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "format":
        return _bare(node.func.value)
    return False


def _shown(call: ast.Call) -> list:
    """The arguments of ``call`` a user reads."""
    fn, args, kw = _callee(call), call.args, {k.arg: k.value for k in call.keywords}
    if fn.startswith(("QgsProcessingParameter", "QgsProcessingOutput")) or fn == "camera_parameter":
        return [*args[1:2], *(v for k, v in kw.items() if k == "description")]
    if fn == "field_parameter":
        return [v for k, v in kw.items() if k == "label"]
    if fn in ("QgsProcessingException", "QPushButton"):
        return [*args[:1], *(v for k, v in kw.items() if k in ("text", "message"))]
    if fn in FEEDBACK and isinstance(call.func, ast.Attribute):
        return list(args[:1])
    if fn == "QAction":
        return [a for a in args if _bare(a)]
    if fn in ("createMessage", "pushMessage"):
        return list(args[:2])
    return []


def untranslated(source: str, name: str = "<source>") -> list[str]:
    """Every user-facing text of ``source`` not given through ``tr()``: ``file:line what``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call):
            found += [f"{name}:{a.lineno} {_callee(node)}" for a in _shown(node) if _bare(a)]
        elif isinstance(node, ast.FunctionDef) and node.name in SHOWN_RETURNS:
            for ret in ast.walk(node):
                if isinstance(ret, ast.Return) and ret.value is not None and _bare(ret.value):
                    found.append(f"{name}:{ret.lineno} {node.name}()")
    return sorted(found, key=lambda f: int(f.split(":")[1].split()[0]))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: p.name)
def test_every_label_and_message_goes_through_tr(path):
    assert untranslated(path.read_text(encoding="utf-8"), path.name) == []


CONTROL = """
class A(BaseAlgorithm):
    def displayName(self):
        return "Plan survey"

    def group(self):
        return f"Flight {planning}"

    def shortHelpString(self):
        return self.tr("Translated: fine")

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterBoolean(self.REPAIR, "Repair", False))
        self.addParameter(QgsProcessingParameterNumber(self.N, description="Count"))
        self.addOutput(QgsProcessingOutputNumber(self.IMAGES, "Images"))
        self.addParameter(field_parameter("gsd_m", label="Ground pixel size"))
        self.addParameter(camera_parameter(self.CAMERA, "Camera", cams))
        self.addParameter(QgsProcessingParameterBoolean(self.OK, self.tr("Fine"), False))

    def _process(self, parameters, context, feedback):
        feedback.pushInfo(f"Wrote {files}")
        feedback.pushWarning("Skipped " + name)
        feedback.reportError("{n} left".format(n=3))
        feedback.setProgressText("Reading")
        feedback.pushInfo(self.tr("Wrote {files}").format(files=files))
        feedback.pushInfo(in_dialog_words(w))
        raise QgsProcessingException(f"the centreline is {n} lines")
"""


def test_the_check_finds_each_kind_of_bare_text():
    """The control: one bare text of each kind is found; the translated ones are not."""
    assert untranslated(CONTROL) == [
        "<source>:4 displayName()",
        "<source>:7 group()",
        "<source>:13 QgsProcessingParameterBoolean",
        "<source>:14 QgsProcessingParameterNumber",
        "<source>:15 QgsProcessingOutputNumber",
        "<source>:16 field_parameter",
        "<source>:17 camera_parameter",
        "<source>:21 pushInfo",
        "<source>:22 pushWarning",
        "<source>:23 reportError",
        "<source>:24 setProgressText",
        "<source>:27 QgsProcessingException",
    ]


def test_metadata_declares_qt6():
    meta = configparser.ConfigParser()
    meta.optionxform = str
    meta.read(PLUGIN / "metadata.txt", encoding="utf-8")
    assert meta["general"].get("supportsQt6") == "True"


def test_qt_only_through_qgis_pyqt():
    """``qgis.PyQt`` is PyQt5 in QGIS 3 and PyQt6 in QGIS 4; PyQt5 or PyQt6 themselves are
    one of the two. No ``exec_()`` (PyQt6 has only ``exec()``)."""
    found = []
    for path in MODULES:
        text = path.read_text(encoding="utf-8")
        for node in ast.walk(ast.parse(text)):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            found += [f"{path.name}:{node.lineno} {n}" for n in names if n.split(".")[0] in ("PyQt5", "PyQt6", "sip")]
        found += [f"{path.name}: exec_(" for _ in re.finditer(r"\bexec_\(", text)]
    assert found == []


def test_qvariant_only_in_compat():
    """QgsField takes a QMetaType.Type from QGIS 3.38 (Qt6 has no QVariant types): compat.py
    picks one, nothing else names QVariant."""
    found = []
    for path in MODULES:
        if path.name == "compat.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Name) and node.id == "QVariant":
                found.append(f"{path.name}:{node.lineno}")
            elif isinstance(node, ast.ImportFrom) and any(a.name == "QVariant" for a in node.names):
                found.append(f"{path.name}:{node.lineno} import")
    assert found == []


# --- the plugin's Qt names in Qt6 itself -------------------------------------------------
QT6_TARGET = Path(__file__).resolve().parent.parent / "build" / "qt6"


def qt_names(source: str) -> list[tuple[str, str, bool]]:
    """Every Qt name a module takes through ``qgis.PyQt``: (module, dotted name, fallback),
    the dotted name with the attribute chain used on it (``Qt.Orientation.Horizontal``).
    ``fallback``: written in an ``else`` or ``except`` branch (compat.py's spellings for QGIS
    builds older than the one the first branch is for, which are Qt5 builds or patch the
    name back in, as QGIS's Qt6 builds do for ``QVariant``'s types)."""
    tree = ast.parse(source)
    fallback: set[int] = set()
    for node in ast.walk(tree):
        branches = node.orelse if isinstance(node, ast.If) else []
        if isinstance(node, ast.Try):
            branches = [n for h in node.handlers for n in h.body]
        for part in branches:
            fallback.update(id(n) for n in ast.walk(part))
    bound: dict[str, str] = {}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("qgis.PyQt."):
            mod = node.module.split(".", 2)[2]
            for alias in node.names:
                bound[alias.asname or alias.name] = mod
                out.append((mod, alias.name, id(node) in fallback))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):  # each chain and its prefixes: all must exist
            chain, base = [], node
            while isinstance(base, ast.Attribute):
                chain.append(base.attr)
                base = base.value
            if isinstance(base, ast.Name) and base.id in bound:
                out.append((bound[base.id], ".".join([base.id, *reversed(chain)]), id(node) in fallback))
    return out


def _pyqt6() -> Path:
    """PyQt6 from PyPI in build/qt6 (pip --target, once): Qt6's own names to check against."""
    import subprocess
    import sys

    stamp = QT6_TARGET / ".ok"
    if not stamp.exists():
        r = subprocess.run(
            [sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check", "--only-binary", ":all:"]
            + ["--target", str(QT6_TARGET), "PyQt6"],
            capture_output=True,
            text=True,
        )
        if r.returncode != 0:
            import os

            msg = "PyQt6 could not be installed from PyPI for the Qt6 check: " + r.stderr.strip()[-300:]
            if os.environ.get("CI") == "true":
                pytest.fail(msg)
            pytest.skip(msg)
        stamp.write_text("PyQt6")
    return QT6_TARGET


@pytest.mark.slow
def test_every_qt_name_the_plugin_uses_is_in_qt6():
    """QGIS 4 runs on Qt6 (PyQt6): every Qt class, function and enum the plugin takes through
    qgis.PyQt, with the attribute chain it uses (scoped enums), exists in PyQt6 as it is spelt
    (this machine's QGIS is 3.22 on Qt5, so this is the Qt6 check it can run). Fails on a
    Qt5-only spelling such as ``Qt.Horizontal`` or QAction from QtWidgets."""
    import json
    import subprocess
    import sys

    target = _pyqt6()
    names = sorted({n for path in MODULES for n in qt_names(path.read_text(encoding="utf-8"))})
    # the control: Qt5-only spellings are found missing
    names_and_controls = names + [("QtCore", "Qt.Horizontal", False), ("QtWidgets", "QAction", False)]
    probe = (
        "import importlib, json, sys\n"
        "missing = []\n"
        "for mod, dotted, fb in json.loads(sys.stdin.read()):\n"
        "    obj = importlib.import_module('PyQt6.' + mod)\n"
        "    try:\n"
        "        for part in dotted.split('.'):\n"
        "            obj = getattr(obj, part)\n"
        "    except AttributeError:\n"
        "        missing.append([mod, dotted, fb])\n"
        "print(json.dumps(missing))\n"
    )
    env = {"PYTHONPATH": str(target), "QT_QPA_PLATFORM": "offscreen", "PATH": "/usr/bin:/bin"}
    r = subprocess.run(
        [sys.executable, "-c", probe], input=json.dumps(names_and_controls), capture_output=True, text=True, env=env
    )
    assert r.returncode == 0, r.stderr[-2000:]
    missing = [tuple(m) for m in json.loads(r.stdout)]
    assert ("QtCore", "Qt.Horizontal", False) in missing and ("QtWidgets", "QAction", False) in missing
    wrong = [m for m in missing if m not in names_and_controls[len(names) :] and not m[2]]
    assert not wrong, f"not in Qt6 (PyQt6) as the plugin spells them: {wrong}"
    assert len(names) > 10  # the control: the plugin's names were found
