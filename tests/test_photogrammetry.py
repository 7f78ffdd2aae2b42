"""The thesis's worked examples (Wade 2014, chapter 3), as DESIGN.md lists them."""

import math

import numpy as np
import pytest

from flightplan_gis import photogrammetry as pg
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.options import flight_options


def setup(db, name, focal, **kw):
    return ImagingSetup(db.get(name), focal, **kw)


def test_football_field_image_counts(db):
    """Section 3.2: Nikon D800, 20 mm, 20 m: dx 7.2 m, dy 9.6 m, 13.8 images x 6.25 strips = 98."""
    g = setup(db, "Nikon D800", 20).at(20)
    assert float(g.base_m) == pytest.approx(7.2, abs=0.05)
    assert float(g.line_spacing_m) == pytest.approx(9.6, abs=1e-9)
    assert 100 / float(g.base_m) == pytest.approx(13.9, abs=0.1)  # the thesis truncates to 13.8
    assert 60 / float(g.line_spacing_m) == pytest.approx(6.25)
    per, strips, total = pg.images_thesis(100, 60, g.base_m, g.line_spacing_m)
    assert (int(per), int(strips), int(total)) == (14, 7, 98)


def test_football_field_30m_and_24mm(db):
    """Section 3.2: 30 m gives 50 images; a 24 mm lens at 20 m gives 136."""
    t = flight_options(setup(db, "Nikon D800", 20), 100, 60, 20, step_m=10, count=2)
    assert [r["images_thesis"] for r in t.rows] == [98, 50]
    t24 = flight_options(setup(db, "Nikon D800", 24), 100, 60, 20, count=1)
    assert t24.rows[0]["images_thesis"] == 136


def test_canon_6d_ground_pixel_size(db):
    """Section 3.3: Canon EOS 6D at 20 m: Gp 4.7 mm with the 28 mm lens, 5.5 mm with 24 mm."""
    assert float(setup(db, "Canon EOS 6D", 28).at(20).gsd_m) * 1000 == pytest.approx(4.7, abs=0.05)
    assert float(setup(db, "Canon EOS 6D", 24).at(20).gsd_m) * 1000 == pytest.approx(5.5, abs=0.05)


def test_sony_a99_accuracies(db):
    """Section 3.3.2: Sony SLT-A99, 35 mm at 50 m: 4.3 mm planimetric, 21 mm height, base 10.3 m;
    20 mm: 7.5 mm planimetric, base 18 m, height within 0.1 mm; 20 mm at 30 m: 4.5 mm and 12.5 mm."""
    g35 = setup(db, "Sony SLT-A99", 35).at(50)
    assert float(g35.sigma_xy_m) * 1000 == pytest.approx(4.3, abs=0.05)
    assert float(g35.sigma_z_m) * 1000 == pytest.approx(21, abs=0.5)
    assert float(g35.base_m) == pytest.approx(10.3, abs=0.05)
    g20 = setup(db, "Sony SLT-A99", 20).at(50)
    assert float(g20.sigma_xy_m) * 1000 == pytest.approx(7.5, abs=0.05)
    assert float(g20.base_m) == pytest.approx(18, abs=0.1)
    assert abs(float(g20.sigma_z_m) - float(g35.sigma_z_m)) * 1000 <= 0.1
    g20_30 = setup(db, "Sony SLT-A99", 20).at(30)
    assert float(g20_30.sigma_xy_m) * 1000 == pytest.approx(4.5, abs=0.05)
    assert float(g20_30.sigma_z_m) * 1000 == pytest.approx(12.5, abs=0.05)


def test_shutter_is_the_same_at_every_height(db):
    """Section 3.5.2: one shutter setting serves every height of a table."""
    t = flight_options(setup(db, "Canon EOS 6D", 24), 100, 60, 10, count=8)
    shutters = [r["shutter_s"] for r in t.rows]
    assert max(shutters) - min(shutters) < 1e-12
    # and it equals 0.5 * epoch / ((1 - p) * px) in closed form
    assert shutters[0] == pytest.approx(0.5 * 2.0 / (0.2 * 5472))


def test_options_table_heights_and_columns(db):
    """Appendix A: eight heights from the minimum in 5 m steps."""
    t = flight_options(setup(db, "Canon EOS 6D", 24), 100, 60, 20)
    assert [r["height_m"] for r in t.rows] == [20, 25, 30, 35, 40, 45, 50, 55]
    keys = {
        "height_m",
        "gsd_mm",
        "footprint_along_m",
        "footprint_across_m",
        "base_m",
        "line_spacing_m",
        "images_per_strip",
        "strips",
        "images_thesis",
        "sigma_xy_mm",
        "sigma_z_mm",
        "max_speed_ms",
        "shutter_s",
        "flight_time_min",
    }
    assert keys <= set(t.rows[0])
    # eq. 14: speed = base / epoch; time = strips * Dx / speed
    r = t.rows[0]
    assert r["max_speed_ms"] == pytest.approx(r["base_m"] / 2.0)
    assert r["flight_time_min"] == pytest.approx(r["strips"] * 100 / r["max_speed_ms"] / 60)


def test_long_side_across_trades_strips_for_height_accuracy(db):
    along = setup(db, "Canon EOS 6D", 24, long_side="along").at(50)
    across = setup(db, "Canon EOS 6D", 24, long_side="across").at(50)
    assert float(across.line_spacing_m) > float(along.line_spacing_m)  # fewer strips
    assert float(across.sigma_z_m) > float(along.sigma_z_m)  # shorter base, worse height
    assert float(across.gsd_m) == float(along.gsd_m)


def test_inverses_round_trip(db):
    s = setup(db, "Sony SLT-A99", 35)
    cam = s.camera
    h = np.array([20.0, 50.0, 120.0])
    g = s.at(h)
    assert np.allclose(pg.height_for_gsd(g.gsd_m, cam.sensor_width_mm, cam.image_width_px, 35), h)
    assert np.allclose(pg.height_for_sigma_xy(g.sigma_xy_m, cam.sensor_width_mm, cam.image_width_px, 35), h)
    assert np.allclose(
        pg.height_for_sigma_z(g.sigma_z_m, cam.sensor_width_mm, cam.sensor_height_mm, cam.image_width_px, 0.8), h
    )


def test_all_rays_height_accuracy():
    """n = 2 rays is the thesis's eq. 13; 5 rays at 80 % overlap shrink it by sqrt(20)."""
    assert pg.sigma_z_all_rays_m(50, 10, 0.004, 2) == pytest.approx(pg.sigma_z_m(50, 10, 0.004))
    assert pg.rays_along_strip(0.8) == 5
    assert pg.sigma_z_all_rays_m(50, 10, 0.004, 5) == pytest.approx(pg.sigma_z_m(50, 10, 0.004) / math.sqrt(20))


def test_depth_of_field():
    # 24 mm, f/8, c = 0.03 mm: H = 24^2/(8*0.03) + 24 mm = 2.424 m
    assert pg.hyperfocal_m(24, 8, 0.03) == pytest.approx(2.424)
    near, far = pg.depth_of_field_m(pg.hyperfocal_m(24, 8, 0.03), 24, 8, 0.03)
    assert near == pytest.approx(2.424 / 2, rel=1e-3) and math.isinf(far)
    n = pg.min_f_number_for_ground(20, 24, 0.0066)
    near, _ = pg.depth_of_field_m(pg.hyperfocal_m(24, n, 0.0066), 24, n, 0.0066)
    assert near == pytest.approx(20, rel=1e-6)
    assert pg.round_up_f_stop(3.1) == 4.0
