"""A mission as its flight software flies it: the waypoints in the order flown, what the
target does on reaching each, and the photos that gives.

The readers (:mod:`.readers`) turn each written file into :class:`Step` records in the
target's own terms; :func:`fly` flies them. Nothing here reads the plan: a mission is judged
by what is in its file.

The aircraft flies straight from waypoint to waypoint at the file's speed, each leg at its
own where the file sets one (corners are not cut, speed changes are at once: the photos are
taken on the straight runs). A target that does not stop at a waypoint
counts it reached ``accept_m`` before it (the acceptance radius) and runs its commands there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, overload

import numpy as np
import numpy.typing as npt

from .. import hooks

if TYPE_CHECKING:
    from pyproj import Transformer

#: the autopilot's terrain's rise from home at points (arrays of lon, lat)
Rise = Callable[[np.ndarray, np.ndarray], np.ndarray]

#: the photos or trigger checks a loop of the flight handles between two polls for a cancel
POLL_EVERY = 1024


class Camera(Enum):
    """What a step's action does to the camera."""

    DISTANCE = "distance"  # MAVLink DO_SET_CAM_TRIGG_DIST: value metres (0: off), now: one photo at once
    PHOTO = "photo"  # one photo here (Litchi's take-photo action, WPML's reachPoint takePhoto)
    EVERY = "every"  # photos at equal distances along the path from here to step ``until`` (WPML, Litchi)
    YAW = "yaw"  # MAVLink CONDITION_YAW: hold this heading (deg from true north) until the next waypoint


@dataclass(frozen=True)
class Action:
    camera: Camera
    value: float = 0.0
    now: bool = False  # DISTANCE: one photo at once ("trigger now")
    until: int = -1  # EVERY: the last step of the run (its index)


@dataclass(frozen=True)
class Step:
    """One waypoint as the target flies it."""

    lon: float
    lat: float
    alt_rel_m: float  # above the take-off point
    accept_m: float = 0.0  # counted reached this far before it (0: the aircraft stops at it)
    #: the heading held on the way to it (deg from true north); None: facing it (the path)
    heading_deg: float | None = None
    #: the heading it turns to on the way to it, from the previous waypoint's (DJI's smoothTransition)
    smooth: bool = False
    actions: tuple[Action, ...] = ()
    #: a terrain-frame waypoint's height above the autopilot's terrain (None: another frame)
    above_terrain_m: float | None = None
    #: the speed on the leg to it, where the file sets one of its own (m/s over the ground; a
    #: fixed wing's through the air); None: the mission's
    speed_ms: float | None = None


@dataclass(frozen=True)
class Target:
    """What a target's camera and autopilot do that the file does not say."""

    name: str
    #: how often the distance trigger compares the distance flown (Hz); 0: exact (DJI, Litchi)
    trigger_rate_hz: float = 0.0
    #: the heading turns this fast (deg/s) when a CONDITION_YAW holds the commands after it
    yaw_rate_dps: float = 45.0
    #: the sequence of commands after a waypoint waits for a CONDITION_YAW to end (ArduPilot)
    yaw_blocks: bool = False
    #: a photo when the distance trigger is switched on, whatever its "trigger now" (PX4)
    shot_when_on: bool = False
    #: the aircraft stops at each waypoint (DJI WPML, DJI Fly, Litchi as written): a photo on
    #: reaching one comes after the stop, which the clock of straight legs does not hold, so
    #: a camera held to its interval is held so there for the trigger's photos alone
    stops: bool = False


@dataclass(frozen=True)
class Air:
    """The wind a mission is flown in, as the aircraft meets it: its ground speed on each
    track (deg from true north -> m/s), the camera's turn from the track (a fixed wing's crab;
    None: none), and the shortest time between two photos the camera takes (a photo due
    sooner is not taken)."""

    ground_speed: Callable[[np.ndarray], np.ndarray]
    crab: Callable[[np.ndarray], np.ndarray] | None = None
    min_interval_s: float = 0.0
    #: the one-off photos (a run's last, a trigger's first) held to the interval too, as a
    #: camera that takes no photo sooner after the last, whoever asks for it, holds them
    one_offs_held: bool = False


@dataclass(frozen=True)
class Flown:
    """The photos a mission takes, in the order taken."""

    target: str
    lon: np.ndarray
    lat: np.ndarray
    alt_rel_m: np.ndarray  # above the take-off point
    heading_deg: np.ndarray  # the aircraft's (and the nadir camera's) heading, from true north
    time_s: np.ndarray  # since the first waypoint
    speed_ms: float
    waypoints: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)

    def __len__(self) -> int:
        return len(self.lon)


def _frame(steps: list[Step]) -> Transformer:
    """An azimuthal equidistant frame about the first waypoint (the local frame PX4 flies in):
    x east, y north, ground metres."""
    from pyproj import Transformer

    lon0, lat0 = steps[0].lon, steps[0].lat
    return Transformer.from_crs(
        "EPSG:4326", f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +datum=WGS84 +units=m", always_xy=True
    )


@overload
def _bearing(dx: float, dy: float) -> float: ...
@overload
def _bearing(dx: np.ndarray, dy: np.ndarray) -> np.ndarray: ...
def _bearing(dx: npt.ArrayLike, dy: npt.ArrayLike) -> float | np.ndarray:
    return np.degrees(np.arctan2(dx, dy)) % 360.0


def fly(
    steps: list[Step], speed_ms: float, target: Target, terrain: Rise | None = None, air: Air | None = None
) -> Flown:
    """The photos taken flying ``steps`` at ``speed_ms``. ``terrain``: the autopilot's
    terrain's rise from home at a point (lon, lat), which a terrain-frame leg holds its
    height above all along it (the height itself linear between the two waypoints').
    ``air``: the wind, which sets each leg's ground speed (the trigger's checks come at its
    rate in time, so further apart on a fast leg), turns a crabbing camera, and drops the
    photos the camera cannot take so soon after the last."""
    if len(steps) < 2:
        none = np.zeros(0)
        return Flown(target.name, none, none, none, none, none, speed_ms, waypoints=len(steps))
    tr = _frame(steps)
    x, y = (np.asarray(v, dtype=float) for v in tr.transform([s.lon for s in steps], [s.lat for s in steps]))
    z = np.array([s.alt_rel_m for s in steps], dtype=float)
    leg = np.hypot(np.diff(x), np.diff(y))
    arc = np.concatenate([[0.0], np.cumsum(leg)])  # arc length at each waypoint
    # where each waypoint is counted reached, along the path
    reached = np.array([0.0] + [arc[i] - min(steps[i].accept_m, leg[i - 1]) for i in range(1, len(steps))], dtype=float)
    reached = np.maximum.accumulate(reached)
    clock = None
    # each leg's commanded speed: the mission's, or the one the file sets for it
    commanded = np.array([speed_ms if st.speed_ms is None else st.speed_ms for st in steps[1:]], dtype=float)
    varied = bool(np.any(np.abs(commanded - speed_ms) > 1e-9))
    if air is not None or varied:  # the time at each waypoint, each leg at its own ground speed
        gs = commanded if air is None else air.ground_speed(_bearing(np.diff(x), np.diff(y))) * commanded / speed_ms
        clock = np.concatenate([[0.0], np.cumsum(leg / np.maximum(gs, 1e-6))])
    path = _Path(x, y, z, arc, steps, clock)
    shots: list[float] = []  # the photos' arc positions: one-off photos
    series: list[float] = []  # and the photos of a series (the distance trigger, equal distances)
    held: dict[int, float] = {}  # leg (to waypoint i) -> CONDITION_YAW heading
    d, ref, s_on = 0.0, None, 0.0
    for i, st in enumerate(steps):
        hooks.checkpoint("the missions as flown", counts=False)  # a waypoint at a time
        delay = 0.0  # arc metres the commands after this waypoint wait for a turn to end
        for a in st.actions:
            at = reached[i] + delay
            if a.camera is Camera.YAW:
                if i + 1 < len(steps):
                    if target.yaw_blocks:
                        before = path.heading(at, held)
                        turn = abs((a.value - before + 180.0) % 360.0 - 180.0)
                        delay += turn / target.yaw_rate_dps * path.speed_on(i + 1, speed_ms)
                    held[i + 1] = a.value
            elif a.camera is Camera.DISTANCE:
                if d > 0 and ref is not None:  # the trigger ran until now
                    series += _distance_shots(path, s_on, at, d, ref, speed_ms, target)
                if a.now or (target.shot_when_on and a.value > 0):  # one photo either way
                    shots.append(at)
                d = max(0.0, a.value)
                ref, s_on = (at if d > 0 else None), at
            elif a.camera is Camera.PHOTO:
                shots.append(at)
            elif a.camera is Camera.EVERY:
                end = arc[a.until] if 0 <= a.until < len(arc) else arc[-1]
                count = int(math.floor((end - arc[i]) / a.value + 1e-9)) + 1 if a.value > 0 else 0
                series += [arc[i] + kk * a.value for kk in range(count)]
    if d > 0 and ref is not None:  # never switched off: photos to the last waypoint
        series += _distance_shots(path, s_on, arc[-1], d, ref, speed_ms, target)
    s, t, heading = _as_taken(path, shots, series, held, speed_ms, air, target.stops)
    px, py, pz = path.at(s)
    lon, lat = tr.transform(px, py, direction="INVERSE")
    if terrain is not None:
        pz = _above_terrain(path, s, np.asarray(pz, dtype=float), lon, lat, terrain)
    return Flown(
        target.name,
        np.asarray(lon, dtype=float),
        np.asarray(lat, dtype=float),
        pz,
        heading,
        t,
        speed_ms,
        waypoints=len(steps),
    )


def _as_taken(
    path: _Path,
    shots: list[float],
    series: list[float],
    held: dict[int, float],
    speed_ms: float,
    air: Air | None,
    stops: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The photos due at arc positions ``shots`` (one-off) and ``series`` (a trigger's) as
    taken, in order: their times (each leg at its ground speed in the wind), the series'
    photos the camera can take at its rate (with ``air.one_offs_held``, the one-off photos'
    too, unless the aircraft ``stops`` at the waypoints that take them), and the camera's
    headings (a crab turned in)."""
    one = np.array(shots, dtype=float)
    many = np.sort(np.array(series, dtype=float))
    clock = path.clock
    if air is not None and air.one_offs_held and not stops:  # a stop before a one-off: its own time
        one, many = np.zeros(0), np.sort(np.concatenate([one, many]))
    if air is not None and air.min_interval_s > 0 and len(many) and clock is not None:
        many = many[_taken(np.interp(many, path.arc, clock), air.min_interval_s, _turned_around(path, many))]
    s = np.sort(np.concatenate([one, many]))
    t = s / speed_ms if clock is None else np.interp(s, path.arc, clock)
    heading = np.empty(len(s), dtype=float)
    for k, v in enumerate(s):
        if k % POLL_EVERY == 0:
            hooks.checkpoint("the missions as flown", counts=False)
        heading[k] = path.heading(v, held)
    if air is not None and air.crab is not None and len(s):
        legs = path.legs_of(s)
        tracks = _bearing(path.x[legs] - path.x[legs - 1], path.y[legs] - path.y[legs - 1])
        heading = (heading + air.crab(tracks)) % 360.0
    return s, t, heading


#: Between two photos the path turns around when its heading swings this much in all (deg).
TURNAROUND_DEG = 150.0


def _turned_around(path: _Path, s: np.ndarray) -> np.ndarray:
    """Which photos at arc positions ``s`` (in order) the path reaches from the one before
    through a turnaround (:data:`TURNAROUND_DEG` of heading or more at its waypoints): the
    aircraft slows to turn there, which the clock of straight legs does not hold."""
    h = _bearing(np.diff(path.x), np.diff(path.y))
    long = np.diff(path.arc) > 1e-6
    h, at = h[long], path.arc[1:][long]  # each leg's heading, and the arc of the waypoint it ends at
    turns = np.abs((np.diff(h) + 180.0) % 360.0 - 180.0)
    out = np.zeros(len(s), dtype=bool)
    if len(h) < 2:
        return out
    swung = np.concatenate([[0.0], np.cumsum(turns)])  # the turning done by each leg's start
    # between two photos, the turns at the waypoints from the first's to the second's, both
    # included: a photo on a turn's waypoint (a line's last, the next line's first) is on it
    upto = swung[np.searchsorted(at[:-1], s, side="right")]
    since = swung[np.searchsorted(at[:-1], s, side="left")]
    out[1:] = upto[1:] - since[:-1] >= TURNAROUND_DEG - 1e-9
    return out


def _taken(t: np.ndarray, least_s: float, fresh: np.ndarray | None = None) -> np.ndarray:
    """Which photos due at times ``t`` (in order) a camera that needs ``least_s`` between two
    takes: each one due that long after the last taken, or (``fresh``) after a turnaround."""
    keep = np.zeros(len(t), dtype=bool)
    last = -math.inf
    new = np.zeros(len(t), dtype=bool) if fresh is None else fresh
    for k, v in enumerate(t.tolist()):
        if k % POLL_EVERY == 0:
            hooks.checkpoint("the missions as flown", counts=False)
        if new[k] or v - last >= least_s - 1e-9:
            keep[k] = True
            last = v
    return keep


def _above_terrain(
    path: _Path, s: npt.ArrayLike, pz: np.ndarray, lon: npt.ArrayLike, lat: npt.ArrayLike, terrain: Rise
) -> np.ndarray:
    """Photo altitudes (above home) on terrain-frame legs: the height above terrain, linear
    between the leg's waypoints, plus the terrain's rise from home under the photo
    (``terrain`` takes arrays of lon and lat)."""
    h = np.array([np.nan if st.above_terrain_m is None else st.above_terrain_m for st in path.steps], dtype=float)
    s = np.asarray(s, dtype=float)
    i = path.legs_of(s)
    on = np.isfinite(h[i]) & np.isfinite(h[i - 1])
    if not on.any():
        return pz
    span = path.arc[i] - path.arc[i - 1]
    f = np.where(span > 0, (s - path.arc[i - 1]) / np.where(span > 0, span, 1.0), 1.0)
    out = pz.copy()
    k = np.flatnonzero(on)
    out[k] = h[i[k] - 1] + f[k] * (h[i[k]] - h[i[k] - 1]) + terrain(np.asarray(lon)[k], np.asarray(lat)[k])
    return out


class _Path:
    """The straight legs between the waypoints, by arc length."""

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        z: np.ndarray,
        arc: np.ndarray,
        steps: list[Step],
        clock: np.ndarray | None = None,
    ) -> None:
        self.x, self.y, self.z, self.arc, self.steps = x, y, z, arc, steps
        #: the time at each waypoint in the wind (None: calm air, one speed)
        self.clock = clock

    def speed_on(self, i: int, calm: float) -> float:
        """The ground speed on the leg to waypoint ``i``."""
        if self.clock is None or i >= len(self.arc):
            return calm
        dt = self.clock[i] - self.clock[i - 1]
        return float((self.arc[i] - self.arc[i - 1]) / dt) if dt > 0 else calm

    def arc_at(self, t: np.ndarray) -> np.ndarray:
        """Where the aircraft is (arc metres) at times ``t`` in the wind."""
        assert self.clock is not None  # in the wind
        where: np.ndarray = np.interp(t, self.clock, self.arc)
        return where

    def leg_of(self, s: float) -> int:
        """The leg (its end waypoint's index, from 1) the arc position ``s`` lies on; at a
        waypoint the one that arrives there (the aircraft photographs there as it arrived,
        before it turns to the next leg)."""
        i = int(np.searchsorted(self.arc, s - 1e-9, side="left"))
        return min(max(i, 1), len(self.arc) - 1)

    def legs_of(self, s: npt.ArrayLike) -> np.ndarray:
        """:meth:`leg_of` of every arc position of the array ``s``."""
        i = np.searchsorted(self.arc, np.asarray(s, dtype=float) - 1e-9, side="left")
        return np.clip(i, 1, len(self.arc) - 1)

    def at(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.asarray(s, dtype=float)
        return np.interp(s, self.arc, self.x), np.interp(s, self.arc, self.y), np.interp(s, self.arc, self.z)

    def heading(self, s: float, held: dict[int, float]) -> float:
        i = self.leg_of(s)
        if i in held:
            return held[i]
        st = self.steps[i]
        track = float(_bearing(self.x[i] - self.x[i - 1], self.y[i] - self.y[i - 1]))
        if st.heading_deg is None:
            return track
        if not st.smooth:
            return st.heading_deg
        prev = self.steps[i - 1].heading_deg
        prev = track if prev is None else prev
        span = self.arc[i] - self.arc[i - 1]
        f = (s - self.arc[i - 1]) / span if span > 0 else 1.0
        turn = (st.heading_deg - prev + 180.0) % 360.0 - 180.0
        return (prev + f * turn) % 360.0


def _distance_shots(
    path: _Path, s0: float, s1: float, d: float, ref: float, speed: float, target: Target
) -> list[float]:
    """The distance trigger between arc positions s0 and s1: a photo each time the straight
    distance from the last photo (or the point where it was switched on, ``ref``) reaches
    ``d``, checked ``target.trigger_rate_hz`` times a second (every check a step further)."""
    if s1 <= s0:
        return []
    step = speed / target.trigger_rate_hz if target.trigger_rate_hz > 0 else min(0.01, d / 100.0)
    if path.clock is not None and target.trigger_rate_hz > 0:  # checks at the rate in time
        t0, t1 = np.interp([s0, s1], path.arc, path.clock)
        samples = path.arc_at(
            t0 + np.arange(1, int(math.ceil((t1 - t0) * target.trigger_rate_hz)) + 1) / target.trigger_rate_hz
        )
        step = float(np.max(np.diff(samples))) if len(samples) > 1 else step
    else:
        samples = s0 + step * np.arange(1, int(math.ceil((s1 - s0) / step)) + 1)
    samples = samples[samples <= s1 + 1e-9]
    if not len(samples):
        return []
    sx, sy, _ = path.at(samples)
    rx, ry, _ = path.at([ref])
    out: list[float] = []
    j, cx, cy = 0, float(rx[0]), float(ry[0])
    window = int(math.ceil(2.0 * d / step)) + 2
    while j < len(samples):
        if len(out) % POLL_EVERY == 0:
            hooks.checkpoint("the missions as flown", counts=False)
        k = slice(j, min(len(samples), j + window))
        far = np.flatnonzero(np.hypot(sx[k] - cx, sy[k] - cy) >= d)
        if not len(far):
            if k.stop >= len(samples):
                break
            j = k.stop  # nothing reached in the window: the path bent back; look on
            continue
        n = j + int(far[0])
        out.append(float(samples[n]))
        cx, cy = float(sx[n]), float(sy[n])
        j = n + 1
    return out
