"""Render the plugin's pictures from the real QGIS desktop: a fresh profile, the plugin from
its ZIP, *Install dependencies* from a wheels folder, *Plan survey*, *Plan corridor survey* and
*Check flight photos* in their dialogs on their defaults over the samples
(tests/qgis/desktop_e2e.py does the clicking, under Xvfb). Writes docs/plugin_result.png (the
plan through a print layout with a legend and a scale bar) and the guide's screenshots,
docs/guide/img/plugin_<algorithm>.png (the desktop after each run) and
plugin_<algorithm>_dialog.png (each dialog as filled in).

    python scripts/render_plugin_picture.py [out.png]      (make plugin-picture)
"""

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.qgis import apps  # noqa: E402


def simulated_photos(base: Path) -> Path:
    """The paddock's plan flown by the simulator with strips 2 and 3 left out: photos whose
    check shows its gaps."""
    plan_dir, photos = base / "plan", base / "photos"
    subprocess.run(
        [sys.executable, "-m", "flightplan_gis", "plan", str(ROOT / "sample_areas" / "paddock_with_dam.geojson")]
        + ["--camera", "DJI Mavic 3 Enterprise", "--height", "60", "--out", str(plan_dir), "--format", "gpkg"],
        check=True,
        capture_output=True,
    )
    subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "simulate_photos.py"), str(plan_dir / "paddock_with_dam.gpkg")]
        + [str(photos), "--leave-out", "2,3"],
        check=True,
        capture_output=True,
    )
    return photos


def main(out: Path) -> Path:
    lacking = apps.missing_tools()
    if lacking:
        raise SystemExit("render_plugin_picture: missing " + ", ".join(lacking) + " (make qgis-deps installs them)")
    base = Path(tempfile.mkdtemp(prefix="plugin-picture-"))
    try:
        config = base / "qgis-config"
        (config / "profiles" / "default").mkdir(parents=True)
        picture = base / "picture.png"
        screens = base / "screens"
        screens.mkdir()
        photos = simulated_photos(base)
        job = {
            "zip": str(apps.plugin_zip()),
            "area": str(ROOT / "sample_areas" / "paddock_with_dam.geojson"),
            "report_dir": str(base / "report"),
            "out": str(base / "found.json"),
            "wheels": str(apps.wheels_folder()),
            "picture": str(picture),
            "screens": str(screens),
            "photos": str(photos),
            "centreline": str(ROOT / "sample_areas" / "road_centreline.geojson"),
        }
        (base / "job.json").write_text(json.dumps(job))
        r = apps.desktop(
            config, ROOT / "tests" / "qgis" / "desktop_e2e.py", extra_env={"FLIGHTPLAN_E2E": str(base / "job.json")}
        )
        found = json.loads((base / "found.json").read_text())
        if "error" in found or not found.get("picture", {}).get("ok"):
            raise SystemExit(f"render_plugin_picture: the desktop run failed: {found.get('error')}\n{r.stderr[-2000:]}")
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(picture, out)
        guide = ROOT / "docs" / "guide" / "img"
        guide.mkdir(parents=True, exist_ok=True)
        for shot in sorted(screens.glob("*.png")):
            shutil.copyfile(shot, guide / shot.name)
            print(guide / shot.name)
        return out
    finally:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    print(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "plugin_result.png"))
