"""The EGM96 geoid the photo check converts ellipsoidal heights with (flightplan_gis.geoid)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flightplan_gis.geoid import undulation

#: NGA's EGM96 test values (outintpt.dat, published with the model's 15-minute interpolation
#: program at earth-info.nga.mil): latitude, longitude (0-360), N in metres. The last but one
#: lies between 359.75 and 0 degrees east, where the grid wraps.
NGA = [
    (38.6281550, 269.7791550, -31.628),
    (-14.6212170, 305.0211140, -2.969),
    (46.8743190, 102.4487290, -43.575),
    (-23.6174460, 133.8747120, 15.871),
    (38.6254730, 359.9995000, 50.066),
    (-0.4667440, 0.0023000, 17.329),
]


def test_the_geoid_meets_ngas_test_values():
    """Bilinear in the 15-minute grid, N is within 6 cm of NGA's values (computed from the
    spherical harmonics), on both sides of the 180th meridian's wrap and of 0 degrees."""
    lat, lon, n = (np.array(v) for v in zip(*NGA))
    for lons in (lon, lon - 360.0):  # 0..360 and -180..180 give the same N
        got = undulation(lons, lat)
        assert np.abs(got - n).max() < 0.06, got - n
    # a control: the points span 94 m of N, so a sign or an axis swapped could not pass
    assert np.ptp(undulation(lon, lat)) > 90.0 and np.abs(undulation(lat, lon) - n).max() > 10.0


GTX = Path("/usr/share/proj/egm96_15.gtx")


@pytest.mark.skipif(not GTX.exists(), reason="PROJ's egm96_15.gtx is not installed (Debian's proj-data has it)")
def test_the_geoid_agrees_with_proj_everywhere():
    """At 20,000 random points, N agrees with PROJ's own interpolation in its EGM96 grid
    (EPSG:4979 to WGS 84 + EGM96 height) to the centimetre the shipped grid is stored to."""
    import pyproj

    pyproj.datadir.append_data_dir(str(GTX.parent))
    t = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4326+5773", always_xy=True)
    rng = np.random.default_rng(7)
    lon, lat = rng.uniform(-180, 180, 20_000), rng.uniform(-89.9, 89.9, 20_000)
    _, _, orthometric = t.transform(lon, lat, np.zeros_like(lon))
    if not np.isfinite(orthometric).all() or np.allclose(orthometric, 0.0):
        pytest.skip("PROJ did not find its EGM96 grid")
    assert np.abs(-orthometric - undulation(lon, lat)).max() < 0.01
