"""Render docs/plugin_result.png from the real QGIS desktop: a fresh profile, the plugin from
its ZIP, *Install dependencies* from a wheels folder, *Plan survey* in its dialog on its
defaults over the paddock sample, and the loaded result exported through a print layout with
a legend and a scale bar (tests/qgis/desktop_e2e.py does the clicking, under Xvfb).

    python scripts/render_plugin_picture.py [out.png]      (make plugin-picture)
"""

import json
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.qgis import apps  # noqa: E402


def main(out: Path) -> Path:
    lacking = apps.missing_tools()
    if lacking:
        raise SystemExit("render_plugin_picture: missing " + ", ".join(lacking) + " (make qgis-deps installs them)")
    base = Path(tempfile.mkdtemp(prefix="plugin-picture-"))
    try:
        config = base / "qgis-config"
        (config / "profiles" / "default").mkdir(parents=True)
        picture = base / "picture.png"
        job = {
            "zip": str(apps.plugin_zip()),
            "area": str(ROOT / "sample_areas" / "paddock_with_dam.geojson"),
            "report_dir": str(base / "report"),
            "out": str(base / "found.json"),
            "wheels": str(apps.wheels_folder()),
            "picture": str(picture),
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
        return out
    finally:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    print(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "plugin_result.png"))
