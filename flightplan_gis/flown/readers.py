"""Each mission format read the way its target reads it, into :class:`~.program.Step` records.

What each target does with each command, and where that is documented, is in the guide's
"Missions as flown" tables (docs/guide/missions.md); the figures a file does not carry (acceptance radius, trigger
rate) are the targets' defaults, as :data:`TARGETS` gives them.
"""

from __future__ import annotations

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, TypeVar, overload

import numpy as np

from ..errors import InputError
from .program import Action, Camera, Rise, Step, Target

#: The targets' defaults that the files do not carry.
#: PX4: the camera_trigger module checks the distance every 50 ms (``poll_interval_usec =
#: 50000``) and takes a photo when the distance trigger is switched on (``update_distance``).
#: ArduPilot: AP_Camera::update at 50 Hz in Copter's scheduler; a CONDITION_YAW holds the
#: commands after it until the heading is reached. DJI Pilot 2 / WPML and Litchi: photos at
#: equal distances counted by the aircraft itself, stopping at each waypoint (no acceptance
#: radius).
TARGETS = {
    "px4": Target("PX4", trigger_rate_hz=20.0, shot_when_on=True),
    "ardupilot": Target("ArduPilot", trigger_rate_hz=50.0, yaw_blocks=True),
    "dji": Target("DJI WPML", stops=True),
    "litchi": Target("Litchi", stops=True),
    "djifly": Target("DJI Fly", stops=True),
}
#: the acceptance radius a vehicle's parameters give (m), their defaults: PX4's NAV_ACC_RAD
#: (navigator_params.c), which a waypoint's own param 2 replaces; ArduPilot Copter's
#: WPNAV_RADIUS (AC_WPNav.cpp), which ignores param 2
ACCEPT_RADIUS_M = {"px4": 10.0, "ardupilot": 2.0}

NAV_WAYPOINT, NAV_RTL, NAV_TAKEOFF = 16, 20, 22
CONDITION_YAW, DO_CHANGE_SPEED, DO_SET_CAM_TRIGG_DIST = 115, 178, 206
#: the commands PX4 refuses a whole mission for ("Mission rejected: item N: unsupported command",
#: PX4-Autopilot's navigator FeasibilityChecker::checkMissionItemValidity, which lists the ones
#: it flies); ArduPilot flies CONDITION_YAW
PX4_REJECTS = frozenset({CONDITION_YAW})
FRAME_AMSL, FRAME_REL_HOME, FRAME_TERRAIN = 0, 3, 10

Ground = Callable[[float, float], float]  # (lon, lat) -> ground elevation, on the home's datum
#: a MAVLink mission item: command, frame and its 7 params (None: NaN, as QGC writes it)
Row = tuple[int, int, Sequence[float | None]]
#: the take-off point: lon, lat and its altitude (AMSL; None: not known)
Home = tuple[float, float, float | None]
PathLike = str | Path

_T = TypeVar("_T")


class Mission:
    """A file's steps, speed and target."""

    def __init__(
        self,
        steps: list[Step],
        speed_ms: float,
        target: Target,
        notes: tuple[str, ...] = (),
        terrain: Rise | None = None,
    ):
        self.steps, self.speed_ms, self.target, self.notes = steps, speed_ms, target, notes
        #: the autopilot's terrain's rise from home at (lon, lat), for terrain-frame legs
        self.terrain = terrain


def _alt(frame: int, alt: float, lon: float, lat: float, home_amsl: float | None, ground: Ground | None) -> float:
    """A MAVLink altitude above the take-off point."""
    if frame in (FRAME_REL_HOME, 6):  # 6: GLOBAL_RELATIVE_ALT_INT
        return alt
    if frame in (FRAME_AMSL, 5):
        if home_amsl is None:
            raise InputError("an AMSL mission needs the take-off point's elevation (the file's home)")
        return alt - home_amsl
    if frame in (FRAME_TERRAIN, 11):
        if ground is None or home_amsl is None:
            raise InputError("a terrain-frame mission is flown over the ground: give the DEM to fly it")
        return alt + ground(lon, lat) - home_amsl
    raise InputError(f"MAVLink frame {frame} is not flown here")


def _autopilot_terrain(
    rows: Sequence[Row], home: Home, ground: Ground | None
) -> tuple[Ground | None, float | None, Rise | None]:
    """For a mission with terrain-frame items over a DEM: ArduPilot's terrain (its grid,
    :mod:`.terrain_grid`), its height at home, and its rise from home at a point; else the
    ground, home's altitude and None. ArduPilot holds such an item's height above that grid,
    relative to home by the grid's rise from home's grid height."""
    home_lon, home_lat, home_amsl = home
    if ground is None or not any(frame in (FRAME_TERRAIN, 11) for _, frame, _ in rows):
        return ground, home_amsl, None
    from .terrain_grid import AutopilotTerrain

    ap = AutopilotTerrain(ground)
    at_home = ap(home_lon, home_lat)

    def rise(lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
        return ap.many(lon, lat) - at_home

    return ap, at_home, rise


def _mavlink(rows: Sequence[Row], firmware: str, home: Home, ground: Ground | None, accept_m: float | None) -> Mission:
    """MAVLink mission items (command, frame, params[7]) as ``firmware`` runs them: a DO
    command after a waypoint runs when that waypoint is reached, in order. ``accept_m``: the
    vehicle's acceptance radius (NAV_ACC_RAD, WPNAV_RADIUS; None: its default)."""
    target = TARGETS[firmware]
    radius_default = ACCEPT_RADIUS_M[firmware] if accept_m is None else accept_m
    home_lon, home_lat, home_amsl = home
    terrain_ground, terrain_home, rise = _autopilot_terrain(rows, home, ground)

    def alt_of(frame: int, alt: float, lon: float, lat: float) -> float:
        if frame in (FRAME_TERRAIN, 11):
            return _alt(frame, alt, lon, lat, terrain_home, terrain_ground)
        return _alt(frame, alt, lon, lat, home_amsl, ground)

    steps: list[Step] = []
    speed = 0.0  # the speed now: the last DO_CHANGE_SPEED's
    first = 0.0  # the mission's: the first DO_CHANGE_SPEED's
    notes: list[str] = []

    def add(action: Action) -> None:
        if not steps:
            raise InputError("a camera command before the first waypoint")
        steps[-1] = replace(steps[-1], actions=steps[-1].actions + (action,))

    for command, frame, given in rows:
        p = [math.nan if v is None else float(v) for v in given]
        if command == NAV_TAKEOFF:
            steps.append(Step(home_lon, home_lat, alt_of(frame, p[6], home_lon, home_lat)))
        elif command == NAV_WAYPOINT:
            lat, lon = p[4], p[5]
            yaw = None
            if firmware == "px4" and not math.isnan(p[3]):
                yaw = p[3] % 360.0  # PX4 flies to the waypoint at its yaw; ArduPilot ignores param 4
            # PX4 takes a waypoint's own radius (param 2); ArduPilot's Copter ignores it
            radius = p[1] if firmware == "px4" and p[1] > 0 else radius_default
            above = p[6] if frame in (FRAME_TERRAIN, 11) else None
            leg = speed if speed > 0 and first > 0 and abs(speed - first) > 1e-9 else None
            steps.append(
                Step(lon, lat, alt_of(frame, p[6], lon, lat), radius, yaw, above_terrain_m=above, speed_ms=leg)
            )
        elif command == NAV_RTL:
            alt = steps[-1].alt_rel_m if steps else 0.0
            steps.append(Step(home_lon, home_lat, alt))
        elif command == DO_SET_CAM_TRIGG_DIST:
            add(Action(Camera.DISTANCE, max(0.0, p[0]), now=p[2] == 1))
        elif command == CONDITION_YAW:
            if p[3] != 0:
                notes.append("a relative CONDITION_YAW is flown as absolute")
            add(Action(Camera.YAW, p[0] % 360.0))
        elif command == DO_CHANGE_SPEED:  # from the next leg on
            speed = p[1] if p[1] > 0 else speed
            first = first or speed
        else:
            notes.append(f"MAVLink command {command} is not simulated")
    if firmware == "px4" and any(command in PX4_REJECTS for command, _, _ in rows):
        # PX4 checks a mission when it is uploaded and flies none of a mission it rejects
        steps = [replace(s, actions=()) for s in steps]
        notes.append("PX4 rejects the mission (MAV_CMD_CONDITION_YAW is an unsupported command): no photo is taken")
    return Mission(steps, first, target, tuple(dict.fromkeys(notes)), terrain=rise)


def read_plan(path: PathLike, ground: Ground | None = None, accept_m: float | None = None) -> Mission:
    """QGroundControl's ``.plan``: its SimpleItems, and a Survey item's stored items (which
    QGC flies until the survey is edited), for the firmware it names."""
    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    m = doc["mission"]
    firmware = {12: "px4", 3: "ardupilot"}.get(m.get("firmwareType"))
    if firmware is None:
        raise InputError(f"firmwareType {m.get('firmwareType')} is neither PX4 (12) nor ArduPilot (3)")
    lat, lon, alt = m["plannedHomePosition"]
    rows: list[Row] = []
    for it in m["items"]:
        inner = it["TransectStyleComplexItem"]["Items"] if it.get("type") == "ComplexItem" else [it]
        rows += [(i["command"], i["frame"], i["params"]) for i in inner]
    mission = _mavlink(rows, firmware, (lon, lat, alt), ground, accept_m)
    if not mission.speed_ms:
        mission.speed_ms = float(m.get("hoverSpeed") or m.get("cruiseSpeed") or 0.0)
    return mission


def read_wpl(path: PathLike, ground: Ground | None = None, accept_m: float | None = None) -> Mission:
    """``QGC WPL 110`` as ArduPilot's loader (Mission Planner) reads it: row 0 is home (AMSL)."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    if not lines or not lines[0].startswith("QGC WPL 110"):
        raise InputError(f"{path} is not a QGC WPL 110 file")
    rows = [ln.split("\t") for ln in lines[1:] if ln.strip()]
    home = rows[0]
    items = [(int(r[3]), int(r[2]), [float(v) for v in r[4:11]]) for r in rows[1:]]
    return _mavlink(items, "ardupilot", (float(home[9]), float(home[8]), float(home[10])), ground, accept_m)


def read_litchi(path: PathLike) -> Mission:
    """Litchi's mission CSV: the aircraft stops at each waypoint (curve size 0), runs its
    actions there, and turns from one waypoint's heading to the next's on the way (the
    mission's Custom heading mode); a photo distance interval takes photos from its waypoint
    to the next."""
    rows = list(csv.DictReader(io.StringIO(Path(path).read_text(encoding="utf-8"))))
    steps: list[Step] = []
    speeds: list[float] = []
    for i, r in enumerate(rows):
        if int(float(r["altitudemode"])) != 0:
            raise InputError("Litchi altitudes above sea level are not flown here")
        actions: list[Action] = []
        for k in range(1, 16):
            kind = int(float(r[f"actiontype{k}"]))
            if kind == 1:
                actions.append(Action(Camera.PHOTO))
            elif kind not in (-1, 0, 4, 5):
                raise InputError(f"Litchi action {kind} is not simulated")
        dist = float(r["photo_distinterval"])
        if dist > 0 and i + 1 < len(rows):
            actions.append(Action(Camera.EVERY, dist, until=i + 1))
        steps.append(
            Step(
                float(r["longitude"]),
                float(r["latitude"]),
                float(r["altitude(m)"]),
                0.0,
                float(r["heading(deg)"]) % 360.0,
                smooth=True,
                actions=tuple(actions),
            )
        )
        speeds.append(float(r["speed(m/s)"]))
    top = max(speeds) if speeds else 0.0
    return Mission(_leg_speeds(steps, speeds, top), top, TARGETS["litchi"])


def _leg_speeds(steps: list[Step], speeds: list[float], base: float) -> list[Step]:
    """The steps with each leg at the speed of the waypoint it starts from (Litchi's and
    WPML's waypoint speed: to the next waypoint), where that differs from the mission's
    ``base``."""
    return [
        st if i == 0 or speeds[i - 1] <= 0 or abs(speeds[i - 1] - base) < 1e-9 else replace(st, speed_ms=speeds[i - 1])
        for i, st in enumerate(steps)
    ]


_K = "{http://www.opengis.net/kml/2.2}"
#: the WPML namespaces: DJI Pilot 2's, and the one DJI Fly writes in its own missions
_WPML = ("{http://www.dji.com/wpmz/1.0.2}", "{http://www.uav.com/wpmz/1.0.2}")


class _Wpml:
    """A WPML document's elements in its own namespace; ``source``: the file, for the errors."""

    def __init__(self, data: bytes, source: PathLike = "waylines.wpml"):
        self.ns = next((ns for ns in _WPML if ns[1:-1].encode() in data), _WPML[0])
        self.root = ET.fromstring(data)
        self.source = source

    @overload
    def t(self, el: ET.Element | None, tag: str) -> str | None: ...
    @overload
    def t(self, el: ET.Element | None, tag: str, default: _T) -> str | _T: ...
    def t(self, el: ET.Element | None, tag: str, default: Any = None) -> Any:
        found = None if el is None else el.find(f"{self.ns}{tag}")
        return default if found is None or found.text is None else found.text.strip()

    def need(self, el: ET.Element | None, tag: str) -> str:
        """The text of ``el``'s ``tag`` element, which the aircraft needs: a file without it
        is said, with the element and where it is missing."""
        text = self.t(el, tag)
        if text is None:
            where = "" if el is None else f" (in {el.tag.rpartition('}')[2]})"
            raise InputError(
                f"{self.source}: waylines.wpml lacks wpml:{tag}{where}, which the aircraft flies by: "
                "write the mission again, or add the element"
            )
        return text

    def all(self, el: ET.Element, tag: str) -> list[ET.Element]:
        return el.findall(f"{self.ns}{tag}")


def _wpml_actions(w: _Wpml, pm: ET.Element, target: str, notes: list[str]) -> tuple[list[Action], bool]:
    """A waypoint's photo actions, and whether it turns the gimbal to nadir."""
    actions: list[Action] = []
    nadir = False
    for g in w.all(pm, "actionGroup"):
        trig = g.find(f"{w.ns}actionTrigger")
        kind = w.t(trig, "actionTriggerType")
        funcs = [w.t(a, "actionActuatorFunc") for a in w.all(g, "action")]
        for a in w.all(g, "action"):
            if w.t(a, "actionActuatorFunc") == "gimbalRotate":
                p = a.find(f"{w.ns}actionActuatorFuncParam")
                nadir = nadir or float(w.t(p, "gimbalPitchRotateAngle", 0)) == -90
        if "takePhoto" not in funcs:
            continue
        if kind == "reachPoint":
            actions.append(Action(Camera.PHOTO))
        elif target == "djifly":
            notes.append(f"DJI Fly runs no {kind} trigger: no photos from it")
        elif kind == "multipleDistance":
            until = int(w.need(g, "actionGroupEndIndex"))
            actions.append(Action(Camera.EVERY, float(w.need(trig, "actionTriggerParam")), until=until))
        else:
            raise InputError(f"WPML action trigger {kind} is not simulated")
    return actions, nadir


def read_wpml(path: PathLike, target: str = "dji") -> Mission:
    """A DJI WPML KMZ's ``waylines.wpml`` (what the aircraft executes): each waypoint flown to
    and stopped at, its heading mode, and its action groups (``reachPoint`` at the waypoint,
    ``multipleDistance`` from the group's first waypoint to its last). ``target``: ``dji``
    (DJI Pilot 2) or ``djifly`` (DJI Fly, which runs ``reachPoint`` actions alone)."""
    with zipfile.ZipFile(path) as z:
        w = _Wpml(z.read("wpmz/waylines.wpml"), path)
    folder = w.root.find(f"{_K}Document/{_K}Folder")
    if folder is None:
        raise InputError(f"{path} has no wayline")
    if w.t(folder, "executeHeightMode") != "relativeToStartPoint":
        raise InputError("only WPML heights relative to the take-off point are flown here")
    speed = float(w.t(folder, "autoFlightSpeed", 0.0))
    steps: list[Step] = []
    speeds: list[float] = []
    nadir = False
    notes: list[str] = []
    for pm in folder.findall(f"{_K}Placemark"):
        where = pm.findtext(f"{_K}Point/{_K}coordinates")
        if where is None:
            raise InputError(f"{path}: a waypoint without coordinates")
        lon, lat = (float(v) for v in where.strip().split(",")[:2])
        hp = pm.find(f"{w.ns}waypointHeadingParam")
        mode = w.t(hp, "waypointHeadingMode", "followWayline")
        heading = float(w.t(hp, "waypointHeadingAngle", 0.0)) % 360.0 if mode in ("smoothTransition", "fixed") else None
        turn = w.t(pm.find(f"{w.ns}waypointTurnParam"), "waypointTurnMode", "")
        if turn and not turn.startswith("toPointAndStop"):
            notes.append(f"turn mode {turn}: flown here as stopping at each waypoint")
        actions, turns_down = _wpml_actions(w, pm, target, notes)
        nadir = nadir or turns_down
        index = w.need(pm, "index")
        if int(index) != len(steps):
            raise InputError(f"WPML waypoint index {index} out of order")
        height = float(w.need(pm, "executeHeight"))
        steps.append(Step(lon, lat, height, 0.0, heading, mode == "smoothTransition", tuple(actions)))
        speeds.append(float(w.t(pm, "waypointSpeed", speed)))
    if not nadir:
        notes.append("the gimbal is never turned to nadir: the photos look wherever it was")
    return Mission(_leg_speeds(steps, speeds, speed), speed, TARGETS[target], tuple(dict.fromkeys(notes)))


def read_mission(path: PathLike, ground: Ground | None = None, accept_m: float | None = None) -> Mission:
    """Any mission file this planner writes, by its name."""
    name = str(path)
    if name.endswith(".plan"):
        return read_plan(path, ground, accept_m)
    if name.endswith(".waypoints"):
        return read_wpl(path, ground, accept_m)
    if name.endswith("_litchi.csv"):
        return read_litchi(path)
    if name.endswith("_wpml.kmz"):
        return read_wpml(path)
    if name.endswith("_djifly.kmz"):
        return read_wpml(path, "djifly")
    raise InputError(f"{path}: not a mission file (.plan, .waypoints, _litchi.csv, _wpml.kmz, _djifly.kmz)")
