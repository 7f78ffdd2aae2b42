"""The plugin's parameter and output names are class constants, as QGIS's own algorithms
have them: each name is written once, where its algorithm defines it, and every parameter
built, read or returned names it through the constant. Read from the source (no QGIS
needed); inside QGIS, tests/test_qgis_plugin.py runs the algorithms themselves."""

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


def _returned_string(fn: ast.FunctionDef) -> str | None:
    """The string a one-line ``name``/``displayName`` returns (through ``self.tr`` or not)."""
    for node in ast.walk(fn):
        if isinstance(node, ast.Return) and node.value is not None:
            v = node.value
            if isinstance(v, ast.Call) and v.args:
                v = v.args[0]
            if isinstance(v, ast.Constant) and isinstance(v.value, str):
                return v.value
    return None


def test_the_stand_ins_name_every_algorithm_as_it_names_itself():
    """Before the packages are installed the provider lists each algorithm by the name and
    title in provider.ALGORITHMS: those are the algorithms' own (read from their source)."""
    tree = ast.parse((PLUGIN / "provider.py").read_text())
    table = next(
        n.value for n in ast.walk(tree) if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "ALGORITHMS"
    )
    listed = {(e.elts[0].value, e.elts[1].value) for e in table.elts}
    own = set()
    for path in sorted(PLUGIN.glob("*_alg.py")):
        for cls in (n for n in ast.walk(ast.parse(path.read_text())) if isinstance(n, ast.ClassDef)):
            fns = {f.name: f for f in cls.body if isinstance(f, ast.FunctionDef)}
            if "name" in fns and "displayName" in fns:
                own.add((_returned_string(fns["name"]), _returned_string(fns["displayName"])))
    assert listed == own
