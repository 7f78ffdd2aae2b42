"""The plugin's parameter and output names are class constants, as QGIS's own algorithms
have them (issue #29): each name is written once, where its algorithm defines it, and every
parameter built, read or returned names it through the constant. Read from the source (no
QGIS needed); inside QGIS, tests/test_qgis_plugin.py runs the algorithms themselves."""

import ast
from pathlib import Path

import pytest

PLUGIN = Path(__file__).resolve().parent.parent / "plugin" / "flightplan_qgis"
ALGORITHMS = sorted(PLUGIN.glob("*_alg.py")) + [PLUGIN / "base.py", PLUGIN / "install.py"]
#: calls whose first argument is a parameter's or an output's name
BUILDERS = ("QgsProcessingParameter", "QgsProcessingOutput")
#: methods whose argument after ``parameters`` (or whose first) is a parameter's name
READERS = ("parameterAs", "parameterDefinition", "invalidSourceError", "invalidSinkError")


def _name(call: ast.Call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def _named_by_literal(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Call):
            continue
        fn, args = _name(node), node.args
        where = None
        if fn.startswith(BUILDERS) or fn == "camera_parameter":
            where = args[:1]
        elif fn.startswith(READERS):
            where = args[1:2] if fn.startswith(("parameterAs", "invalidS")) else args[:1]
        elif fn == "get" and getattr(getattr(node.func, "value", None), "id", "") == "parameters":
            where = args[:1]
        for a in where or ():
            if isinstance(a, ast.Constant) and isinstance(a.value, str):
                found.append(f"{path.name}:{node.lineno} {fn}({a.value!r})")
    return found


@pytest.mark.parametrize("path", ALGORITHMS, ids=lambda p: p.name)
def test_parameters_are_named_by_their_constants(path):
    assert _named_by_literal(path) == []


def test_each_constant_is_its_own_name():
    """``INPUT = "INPUT"``: a constant whose value differs from its name would rename a
    parameter that saved models keep; a field's parameter takes the field's name."""
    for path in ALGORITHMS:
        for cls in (n for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.ClassDef)):
            for stmt in cls.body:
                if isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 and isinstance(stmt.targets[0], ast.Name):
                    name, value = stmt.targets[0].id, stmt.value
                    if name.isupper() and isinstance(value, ast.Constant) and isinstance(value.value, str):
                        assert value.value == name, f"{path.name}: {name} = {value.value!r}"


def test_the_check_finds_a_literal_name(tmp_path):
    """The control: a parameter read by its literal name is found."""
    bad = tmp_path / "bad_alg.py"
    bad.write_text(
        "class A:\n    def run(self, parameters, context):\n"
        "        return self.parameterAsDouble(parameters, 'HEIGHT_M', context)\n"
    )
    assert _named_by_literal(bad) == ["bad_alg.py:3 parameterAsDouble('HEIGHT_M')"]
