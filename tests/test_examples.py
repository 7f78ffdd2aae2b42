"""Words that stay true: every `$ flightplan ...` example of the README and of each page of the
guide (docs/guide/*.md) is run, each file's in order in a folder of its own beside a copy of
the sample areas (a later example may read an earlier one's outputs), and prints exactly what
the page shows; so is a `$ python scripts/...` step between them. The plugin's help examples,
and the guide's Python example of the plugin, give the numbers they state."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT, SAMPLES
from tests.helpers import flightplan_in_process

#: The pages whose examples are run: the README, then the guide's pages by name.
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs" / "guide").glob("*.md"))]
#: What an example may run: the command line, or one of the project's scripts.
COMMANDS = ("$ flightplan ", "$ python scripts/")


def page_examples(path):
    """(command line, the lines the page shows it printing) of one page, in its order: a line
    in a fenced block that starts with one of COMMANDS (continued by a trailing backslash),
    and the lines after it up to the block's end or the next command."""
    lines = path.read_text(encoding="utf-8").split("\n")
    out, k, fenced = [], 0, False
    while k < len(lines):
        line = lines[k]
        if line.startswith("```"):
            fenced = not fenced
            k += 1
            continue
        if not (fenced and line.startswith(COMMANDS)):
            k += 1
            continue
        cmd = [line[2:]]
        while cmd[-1].endswith("\\"):
            k += 1
            cmd[-1] = cmd[-1][:-1]
            cmd.append(lines[k].strip())
        k += 1
        shown = []
        while not lines[k].startswith(("```", *COMMANDS)):
            shown.append(lines[k])
            k += 1
        out.append((" ".join(c.strip() for c in cmd), shown))
    return out


EXAMPLES = {p: page_examples(p) for p in PAGES}
CASES = [(p, i) for p, examples in EXAMPLES.items() for i in range(len(examples))]


def _id(case):
    page, i = case
    return f"{page.name}:{i + 1}:{EXAMPLES[page][i][0][:50]}"


def test_the_pages_have_their_examples():
    every = [cmd for examples in EXAMPLES.values() for cmd, _ in examples]
    assert len(EXAMPLES[ROOT / "README.md"]) >= 1
    assert len(every) >= 14
    assert any("--format djifly" in cmd for cmd in every)  # the control: the newest one is read
    assert any(cmd.startswith("python scripts/simulate_photos.py") for cmd in every)
    for page, examples in EXAMPLES.items():
        for cmd, shown in examples:
            assert shown, f"{page.name}: {cmd} shows no output"


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """A folder a page, and how many of its examples have run there: the sample areas copied
    in, the project's scripts beside them, and each example's outputs kept for the next (as
    in a reader's own folder)."""
    made = {}

    def folder(page):
        if page not in made:
            d = tmp_path_factory.mktemp(page.stem)
            shutil.copytree(SAMPLES, d / "sample_areas")
            (d / "scripts").symlink_to(ROOT / "scripts", target_is_directory=True)
            made[page] = [d, 0]
        return made[page]

    return folder


def run_example(cmd, cwd):
    """What a command prints: its stdout's lines and its 'flightplan:' lines on stderr."""
    args = shlex.split(cmd)
    if args[0] == "python":
        r = subprocess.run([sys.executable, *args[1:]], cwd=cwd, capture_output=True, text=True)
    else:
        r = flightplan_in_process(*args[1:], cwd=cwd)
    assert r.returncode == 0, f"{cmd}\n{r.stderr}"
    return r.stdout.rstrip("\n").split("\n") + [ln for ln in r.stderr.splitlines() if ln.startswith("flightplan:")]


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_each_example_prints_what_its_page_shows(case, folders):
    page, i = case
    state = folders(page)
    cwd, done = state
    for earlier, _ in EXAMPLES[page][done:i]:  # run first when a selection left them out
        run_example(earlier, cwd)
    state[1] = i + 1
    cmd, shown = EXAMPLES[page][i]
    assert run_example(cmd, cwd) == shown, f"{page.relative_to(ROOT)}: {cmd}"


def _help_example(module: str) -> str:
    """An algorithm's help example, read from the plugin's source (the plugin imports QGIS)."""
    text = (ROOT / "plugin" / "flightplan_qgis" / module).read_text(encoding="utf-8")
    m = re.search(r'"Example: (.*?)"\n\s*\)', text, flags=re.S)
    assert m, module
    return re.sub(r'"\s*"', "", m.group(1))


def _paddock_at_30_m(db):
    """The paddock sample with a Canon EOS 6D, 24 mm, at 30 m, planned as the dialog plans it
    (its defaults: the faster sensor side, 80/60 %)."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    cam = db.get("Canon EOS 6D")
    return plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"),
        ImagingSetup(cam, 24.0, epoch_s=cam.default_interval_s),
        PlanSettings(height_m=30, long_side="auto"),
    )


def test_the_plan_survey_help_example_gives_what_it_says(db):
    """'the paddock sample with a Canon EOS 6D, 24 mm, at 30 m gives N camera stations on M
    strips'; and the guide's Python example of the plugin, the same plan, prints N M."""
    said = _help_example("plan_alg.py")
    m = re.search(r"Canon EOS 6D, 24 mm, at 30 m gives ([\d,]+) camera stations on (\d+) strips", said)
    assert m, said
    p = _paddock_at_30_m(db)
    assert (int(m.group(1).replace(",", "")), int(m.group(2))) == (p.images, p.strips)
    guide = (ROOT / "docs" / "guide" / "plugin.md").read_text(encoding="utf-8")
    example = re.search(r"```python\n(.*?)```", guide, flags=re.S)
    assert example and '"CAMERA": "Canon EOS 6D"' in example.group(1) and '"HEIGHT_M": 30' in example.group(1)
    printed = re.search(r'print\(res\["IMAGES"\], res\["STRIPS"\]\)  # (\d+) (\d+)', example.group(1))
    assert printed, example.group(1)
    assert (int(printed.group(1)), int(printed.group(2))) == (p.images, p.strips)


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
