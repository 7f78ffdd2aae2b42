import math

import numpy as np
import pytest

from flightplan_gis import georef
from flightplan_gis.errors import InputError


def test_sync_error_thesis_example():
    """Section 2.4.2: 5 m/s with the position 0.1 s after the exposure is 0.5 m off."""
    b = georef.budget(50, 5, 0, 0, 0, 0, 0.1)
    assert b.sync_m == pytest.approx(0.5)
    assert b.horizontal_m == pytest.approx(0.5)


def test_terms_and_quadrature():
    b = georef.budget(100, 10, 0.02, 0.03, 0.1, 0.2, 0.01, corner_distance_m=60)
    assert b.tilt_m == pytest.approx(100 * math.tan(math.radians(0.1)))
    assert b.yaw_m == pytest.approx(60 * math.tan(math.radians(0.2)))
    assert b.sync_m == pytest.approx(0.1)
    assert b.horizontal_m == pytest.approx(math.sqrt(0.02**2 + b.tilt_m**2 + b.yaw_m**2 + 0.1**2))
    assert b.vertical_m == pytest.approx(math.sqrt(0.03**2 + (60 * math.tan(math.radians(0.1))) ** 2))


def test_inverse_meets_the_target():
    req = georef.requirement(0.05, 80, 8, 0.02, corner_distance_m=50)
    b = georef.budget(80, 8, 0.02, 0, req.roll_pitch_deg, req.yaw_deg, req.sync_ms / 1000, 50)
    assert b.horizontal_m == pytest.approx(0.05)
    with pytest.raises(InputError):
        georef.requirement(0.01, 80, 8, 0.02)


def test_yaw_needs_a_footprint():
    with pytest.raises(InputError):
        georef.budget(50, 5, 0.02, 0.03, 0.1, 0.1, 0.0)


def test_lever_arm_rotation_order():
    """x0 = xa - R e; R = Rz(yaw) Ry(pitch) Rx(roll), body forward-right-down to NED."""
    e = np.array([0.0, 0.0, -0.3])  # antenna 0.3 m above the camera
    assert np.allclose(georef.camera_centre_from_antenna(np.zeros(3), e), [0, 0, 0.3])
    # a forward lever arm with heading 90 (east) points east
    x0 = georef.camera_centre_from_antenna(np.zeros(3), [1.0, 0, 0], yaw_deg=90)
    assert np.allclose(x0, [0, -1, 0])
    # roll 90 deg turns the body's down axis to the west (-east): z-down lever arm moves west
    x0 = georef.camera_centre_from_antenna(np.zeros(3), [0, 0, 1.0], roll_deg=90)
    assert np.allclose(x0, [0, 1, 0])
