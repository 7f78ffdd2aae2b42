"""Each option defined once (flightplan_gis.fields), the command line's options and the
dialog's parameters built from it, and the library's messages in each shell's words."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

from flightplan_gis.cli.app import build_parser
from flightplan_gis.errors import InputError
from flightplan_gis.fields import FIELDS, Shell, render
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = ROOT / "flightplan_gis"
PLUGIN = ROOT / "plugin" / "flightplan_qgis"
NUMBERS = [f for f in FIELDS.values() if f.low is not None and f.high is not None]


def plan_actions():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return {opt: a for a in sub.choices["plan"]._actions for opt in a.option_strings}


@pytest.mark.parametrize("f", [f for f in NUMBERS if f.flag in plan_actions()], ids=lambda f: f.name)
def test_the_command_lines_numbers_take_the_fields_range_and_default(f):
    action = plan_actions()[f.flag]
    assert action.default == f.default
    assert action.type(repr(f.low)) == f.low and action.type(repr(f.high)) == f.high
    span = f.high - f.low
    for outside in (f.low - 0.01 * span - 0.01, f.high + 0.01 * span + 0.01):
        with pytest.raises(Exception, match=r"must be"):
            action.type(repr(outside))


def test_every_plan_field_with_a_flag_is_an_option_of_plan():
    actions = plan_actions()
    for name in [
        "height_m",
        "gsd_m",
        "azimuth_deg",
        "max_speed_ms",
        "min_speed_ms",
        "turn_s",
        "turnaround_m",
        "endurance_min",
        "reserve",
        "height_warning_m",
        "corridor_width_m",
        "terrain_tolerance_m",
        "max_climb_ms",
        "home_alt_m",
        "forward",
        "side",
        "epoch_s",
        "focal_mm",
    ]:
        assert FIELDS[name].flag in actions, name


def _strings(path: Path):
    """(line, text) of every string literal of a module that is not a docstring."""
    src = path.read_text()
    docs = set()
    for node in ast.walk(ast.parse(src)):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            value = body[0].value
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                docs.update(range(body[0].lineno, body[0].end_lineno + 1))
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type == tokenize.STRING and tok.start[0] not in docs:
            yield tok.start[0], tok.string


def test_the_library_names_options_by_their_fields_not_by_the_command_lines_flags():
    flags = {f.flag for f in FIELDS.values()}
    found, unknown = [], []
    for path in LIBRARY.rglob("*.py"):
        if "cli" in path.relative_to(LIBRARY).parts or path.name == "fields.py":
            continue
        for line, text in _strings(path):
            found += [f"{path.name}:{line} {m}" for m in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", text) if m in flags]
            unknown += [f"{path.name}:{line} {m}" for m in re.findall(r"⟦([a-z0-9_]+)⟧", text) if m not in FIELDS]
    assert not found, found
    assert not unknown, unknown  # a misspelt field would reach the user as it is


def test_a_message_in_each_shells_words():
    with pytest.raises(InputError) as exc:
        PlanSettings(height_m=5000)
    cli, dialog = str(exc.value), exc.value.in_words(Shell.DIALOG)
    assert "--height" in cli and "must be 1 to 1500 m, got 5000" in cli
    assert "'Flying height'" in dialog and "--" not in dialog and "⟦" not in dialog
    with pytest.raises(InputError) as exc:
        PlanSettings()
    assert exc.value.in_words(Shell.DIALOG) == "give exactly one of 'Flying height' and 'Ground pixel size'"
    assert str(exc.value) == "give exactly one of --height and --gsd"
    assert render("⟦nosuch⟧ stays") == "⟦nosuch⟧ stays"  # not a field: left for the test above to catch


def test_the_library_checks_the_fields_ranges(db):
    cam = db.get("DJI Mavic 3 Enterprise")
    for name, value in (("reserve", 0.95), ("max_speed_ms", 41.0), ("turnaround_m", -1.0), ("azimuth_deg", 400.0)):
        with pytest.raises(InputError, match=re.escape(FIELDS[name].flag)):
            PlanSettings(height_m=60, **{name: value})
    PlanSettings(height_m=60, reserve=0.9, max_speed_ms=40.0, turnaround_m=0.0, azimuth_deg=-360.0)
    with pytest.raises(InputError, match=r"forward overlap \(--forward\) must be 0 to 95 %, got 96"):
        ImagingSetup(cam, cam.resolve_focal(None), forward=0.96)


def test_the_plugin_builds_the_fields_parameters_from_them():
    """No number parameter of a field is written out by hand in the plugin: each comes from
    field_parameter, so its range, default and label are the library's (the dialog's
    values themselves are checked inside QGIS, tests/test_qgis_plugin.py)."""
    params = {f.param for f in NUMBERS if f.param}
    by_hand = []
    for path in PLUGIN.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "QgsProcessingParameterNumber":
                first = node.args[0] if node.args else None
                if isinstance(first, ast.Constant) and first.value in params:
                    by_hand.append(f"{path.name}:{node.lineno} {first.value}")
    assert not by_hand, by_hand
    assert not any("DIALOG_NAMES" in p.read_text() for p in PLUGIN.glob("*.py"))


def test_a_dialog_shows_each_number_with_its_units_decimals():
    """Whole percents, tenths of a metre, hundredths of a m/s: never QGIS's six decimals."""
    from flightplan_gis.fields import FIELDS

    assert FIELDS["forward"].decimals == 0 and FIELDS["height_m"].decimals == 1
    assert FIELDS["max_speed_ms"].decimals == 2 and FIELDS["gsd_m"].decimals == 2
    assert all(0 <= f.decimals <= 2 for f in FIELDS.values())
