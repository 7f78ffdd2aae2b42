"""The as-flown simulation holds the camera to its trigger interval in calm air as in the
wind (``flightplan_gis.flown.air_of``): a photo due sooner than the interval after the last
is not taken, but for the first after a turnaround, whose time (the aircraft slowing to turn)
the clock of straight legs does not hold."""

from __future__ import annotations

import numpy as np

from flightplan_gis.flown.program import _Path, _taken, _turned_around


def _path(pts):
    a = np.asarray(pts, dtype=float)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(a, axis=0).T))])
    return _Path(a[:, 0], a[:, 1], np.zeros(len(a)), arc, [], arc / 10.0)  # 10 m/s


def test_a_photo_too_soon_on_a_straight_line_is_not_taken():
    path = _path([(0, 0), (0, 100)])
    s = np.array([0.0, 20.0, 30.0, 50.0])  # the third 1 s after the second, at 10 m/s
    keep = _taken(s / 10.0, 2.0, _turned_around(path, s))
    assert keep.tolist() == [True, True, False, True]


def test_the_first_photo_after_a_turnaround_is_taken_however_soon():
    # out 50 m north, 10 m east, back south: a U-turn of two right angles
    path = _path([(0, 0), (0, 50), (10, 50), (10, 0)])
    s = np.array([30.0, 50.0, 60.0, 80.0])  # 50: the first corner; 60: after the second
    fresh = _turned_around(path, s)
    assert fresh.tolist() == [False, False, True, False]
    assert _taken(s / 10.0, 2.0, fresh).tolist() == [True, True, True, True]


def test_a_bend_is_not_a_turnaround():
    path = _path([(0, 0), (0, 50), (30, 90)])  # a 37 degree bend
    s = np.array([40.0, 50.0, 60.0])
    assert not _turned_around(path, s).any()
    assert _taken(s / 10.0, 2.0, _turned_around(path, s)).tolist() == [True, False, True]


def test_a_camera_held_to_its_interval_for_every_photo_drops_a_one_off_photo_due_too_soon():
    """A run's last photo, asked for at its waypoint 0.3 s after the trigger's last: the
    trigger's photos alone are held to the interval unless the camera holds every photo so."""
    from flightplan_gis.flown.program import Air, _as_taken

    path = _path([(0, 0), (0, 100)])  # 10 m/s
    series, shots = [0.0, 25.0, 50.0, 75.0], [78.0]  # the last 0.3 s after the series' last

    def speed(track):
        return np.full(np.shape(track), 10.0)

    loose, _, _ = _as_taken(path, shots, series, {1: 0.0}, 10.0, Air(speed, None, 2.0))
    held, _, _ = _as_taken(path, shots, series, {1: 0.0}, 10.0, Air(speed, None, 2.0, one_offs_held=True))
    assert loose.tolist() == [0.0, 25.0, 50.0, 75.0, 78.0]
    assert held.tolist() == [0.0, 25.0, 50.0, 75.0]
    # due an interval after the last, it is taken
    later, _, _ = _as_taken(path, [95.0], series, {1: 0.0}, 10.0, Air(speed, None, 2.0, one_offs_held=True))
    assert later.tolist() == [0.0, 25.0, 50.0, 75.0, 95.0]


def test_an_aircraft_that_stops_at_each_waypoint_takes_its_waypoint_photo_after_the_stop():
    """DJI WPML, DJI Fly and Litchi stop at each waypoint: a one-off photo there comes after
    the stop, which the clock of straight legs does not hold, so it is not held to the
    interval; the trigger's photos still are."""
    from flightplan_gis.flown.program import Air, _as_taken

    path = _path([(0, 0), (0, 100)])

    def speed(track):
        return np.full(np.shape(track), 10.0)

    air = Air(speed, None, 2.0, one_offs_held=True)
    stopped, _, _ = _as_taken(path, [78.0], [0.0, 25.0, 50.0, 60.0, 75.0], {1: 0.0}, 10.0, air, stops=True)
    assert stopped.tolist() == [0.0, 25.0, 50.0, 75.0, 78.0]  # 60: 1 s after 50, not taken
