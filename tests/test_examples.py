"""Words that stay true: every `$ flightplan ...` example of the README is run, in a folder of
its own beside a copy of the sample areas, and prints exactly what the README shows; the
plugin's help examples give the numbers they state."""

from __future__ import annotations

import re
import shlex
import shutil

import pytest

from tests.conftest import ROOT, SAMPLES
from tests.helpers import flightplan_in_process


def readme_examples():
    """(command line, the lines the README shows it printing), in the README's order."""
    lines = (ROOT / "README.md").read_text(encoding="utf-8").split("\n")
    out, k = [], 0
    while k < len(lines):
        if not lines[k].startswith("$ flightplan"):
            k += 1
            continue
        cmd = [lines[k][2:]]
        while cmd[-1].endswith("\\"):
            k += 1
            cmd[-1] = cmd[-1][:-1]
            cmd.append(lines[k].strip())
        k += 1
        shown = []
        while not lines[k].startswith("```"):
            shown.append(lines[k])
            k += 1
        out.append((" ".join(c.strip() for c in cmd), shown))
    return out


EXAMPLES = readme_examples()


def test_the_readme_has_its_examples():
    assert len(EXAMPLES) >= 6
    assert any("--format djifly" in cmd for cmd, _ in EXAMPLES)  # the control: the newest one is read


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder where the README's commands run: the sample areas copied in, and the outputs
    of each example kept for the next (as in a reader's own folder)."""
    d = tmp_path_factory.mktemp("readme")
    shutil.copytree(SAMPLES, d / "sample_areas")
    return d


@pytest.mark.slow
@pytest.mark.parametrize("cmd,shown", EXAMPLES, ids=[c[:60] for c, _ in EXAMPLES])
def test_each_readme_example_prints_what_the_readme_shows(cmd, shown, folder):
    args = shlex.split(cmd)[1:]
    r = flightplan_in_process(*args, cwd=folder)
    assert r.returncode == 0, r.stderr
    printed = r.stdout.rstrip("\n").split("\n") + [ln for ln in r.stderr.splitlines() if ln.startswith("flightplan:")]
    assert printed == shown


def _help_example(module: str) -> str:
    """An algorithm's help example, read from the plugin's source (the plugin imports QGIS)."""
    text = (ROOT / "plugin" / "flightplan_qgis" / module).read_text(encoding="utf-8")
    m = re.search(r'"Example: (.*?)"\n\s*\)', text, flags=re.S)
    assert m, module
    return re.sub(r'"\s*"', "", m.group(1))


def test_the_plan_survey_help_example_gives_what_it_says(db):
    """'the paddock sample with a Canon EOS 6D, 24 mm, at 30 m gives N camera stations on M
    strips': planned as the dialog plans it (its defaults: the faster sensor side, 80/60 %)."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    said = _help_example("plan_alg.py")
    m = re.search(r"Canon EOS 6D, 24 mm, at 30 m gives ([\d,]+) camera stations on (\d+) strips", said)
    assert m, said
    cam = db.get("Canon EOS 6D")
    p = plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"),
        ImagingSetup(cam, 24.0, epoch_s=cam.default_interval_s),
        PlanSettings(height_m=30, long_side="auto"),
    )
    assert (int(m.group(1).replace(",", "")), int(m.group(2))) == (p.images, p.strips)


def test_the_corridor_help_example_gives_what_it_says(db):
    from flightplan_gis.corridor import corridor_area, read_centreline
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    said = _help_example("corridor_alg.py")
    m = re.search(r"gives (\d+) offset lines of ([\d,]+) camera stations", said)
    assert m, said
    line, name, _ = read_centreline(SAMPLES / "road_centreline.geojson")
    area, cor = corridor_area(line, 80.0, name)
    cam = db.get("DJI Mavic 3 Enterprise")
    p = plan_survey(
        area,
        ImagingSetup(cam, cam.focal_mm[0], epoch_s=cam.default_interval_s),
        PlanSettings(height_m=80, corridor=cor, long_side="auto"),
    )
    assert (int(m.group(1)), int(m.group(2).replace(",", ""))) == (p.strips, p.images)
