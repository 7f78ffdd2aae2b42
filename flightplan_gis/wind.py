"""The wind a survey is flown in, and what it does to the aircraft: its ground speed on
each track, the airspeed that takes, the crab of a fixed camera, and the battery it burns.

Conventions: a wind is given by its speed (m/s) and the direction it blows *from*, in
degrees clockwise from true north (as a weather report gives it: a west wind, 270°, blows
towards the east). A track is the direction of travel over the ground, from true north.

Two airframes fly our missions differently:

- a **multirotor** holds the mission's ground speed (its position controller tracks the
  waypoints over the ground) and tilts into the wind, its gimbal keeping the camera on the
  track: no crab. Where holding the ground speed would take more airspeed than it has, it
  flies as fast over the ground as its airspeed allows on the track.
- a **fixed wing** holds its airspeed and turns its nose into the wind to keep its track
  (the crab angle); a camera fixed to the airframe turns with it. Downwind its ground speed
  is the airspeed plus the tail wind.

The battery: a fixed wing at its cruise airspeed draws about the same power in any wind,
so its endurance is a time. A multirotor's power follows its airspeed; the planner uses the
rotary-wing power curve of Zeng, Xu and Zhang (2019), "Energy minimization for wireless
communication with rotary-wing UAV", IEEE Trans. Wireless Commun. 18(4), eq. (12) with its
Table I parameters, as a ratio to the power at the calm-air survey speed (the speed the
rated endurance is counted at). The ratio is never taken below 1: wind never stretches the
rated endurance.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .choices import Airframe
from .errors import InputError

#: The strongest wind a plan is made for (m/s): hurricane force on the Beaufort scale.
MAX_WIND_MS = 33.0

#: The sixteen compass points a wind may be given by (degrees from true north).
COMPASS = {
    name: i * 22.5
    for i, name in enumerate(
        ("N", "NNE", "NE", "ENE", "E", "ESE", "SE", "SSE", "S", "SSW", "SW", "WSW", "W", "WNW", "NW", "NNW")
    )
}

_WIND = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*@\s*([A-Za-z]{1,3}|-?[0-9]*\.?[0-9]+)\s*$")


@dataclass(frozen=True)
class Wind:
    """A steady wind: ``speed_ms`` blowing from ``from_deg`` (true north, clockwise)."""

    speed_ms: float
    from_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_ms) and 0.0 <= self.speed_ms <= MAX_WIND_MS):
            raise InputError(
                f"a wind of {self.speed_ms:g} m/s cannot be flown in: give ⟦wind⟧ from 0 to {MAX_WIND_MS:g} m/s"
            )
        if not (math.isfinite(self.from_deg) and -360.0 <= self.from_deg <= 360.0):
            raise InputError(f"a wind from {self.from_deg:g}° is not a direction: give ⟦wind⟧ from 0 to 360°")
        object.__setattr__(self, "from_deg", self.from_deg % 360.0)

    @property
    def calm(self) -> bool:
        return self.speed_ms == 0.0

    @property
    def to_deg(self) -> float:
        """The direction the air moves towards."""
        return (self.from_deg + 180.0) % 360.0

    def components(self, track_deg: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The wind along each track (tail wind positive) and across it (from the left
        positive), m/s."""
        a = np.radians(np.asarray(track_deg, dtype=float) - self.to_deg)
        return self.speed_ms * np.cos(a), -self.speed_ms * np.sin(a)

    def __str__(self) -> str:
        return f"{self.speed_ms:g} m/s from {self.from_deg:g}°"


def parse_wind(text: str) -> Wind:
    """``SPEED@FROM``: m/s, and the direction it blows from in degrees or as a compass point
    (``8@270``, ``8@W``, ``5.5@NNE``)."""
    m = _WIND.match(text or "")
    if not m:
        raise InputError(
            f"wind {text!r} is not SPEED@FROM: give the speed in m/s and the direction it blows from, in degrees "
            "from true north or as a compass point (8@270, 8@W)"
        )
    speed, where = m.groups()
    if where[0].isalpha():
        if where.upper() not in COMPASS:
            raise InputError(f"wind direction {where!r} is not a compass point: use N, NNE, NE, … NNW or degrees")
        return Wind(float(speed), COMPASS[where.upper()])
    return Wind(float(speed), float(where))


# Zeng, Xu and Zhang (2019), Table I: blade profile and induced power in hover (W), the tip
# speed of the rotor blade and the mean rotor induced velocity in hover (m/s), the fuselage
# drag ratio, air density (kg/m³), rotor solidity and disc area (m²).
_P0, _PI, _UTIP, _V0, _D0, _RHO, _S, _A = 79.8563, 88.6279, 120.0, 4.03, 0.6, 1.225, 0.05, 0.503


def rotary_power_w(v_air: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """A rotary-wing aircraft's power at airspeed ``v_air`` (m/s): Zeng et al. (2019) eq. (12)."""
    v = np.asarray(v_air, dtype=float)
    blade = _P0 * (1.0 + 3.0 * v**2 / _UTIP**2)
    induced = _PI * np.sqrt(np.sqrt(1.0 + v**4 / (4.0 * _V0**4)) - v**2 / (2.0 * _V0**2))
    parasite = 0.5 * _D0 * _RHO * _S * _A * v**3
    return blade + induced + parasite


@dataclass(frozen=True)
class Kinematics:
    """How the aircraft goes over the ground in ``wind``. ``speed_ms``: the mission's speed
    (over the ground for a multirotor, through the air for a fixed wing); ``max_airspeed_ms``:
    the fastest the aircraft flies through the air."""

    wind: Wind
    airframe: Airframe
    speed_ms: float
    max_airspeed_ms: float

    @property
    def holds_ground_speed(self) -> bool:
        return self.airframe == Airframe.MULTIROTOR

    def ground_speed(self, track_deg: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The ground speed on each track (m/s); 0 where the aircraft cannot make way."""
        along, across = self.wind.components(track_deg)
        if self.holds_ground_speed:
            need = np.hypot(self.speed_ms - along, across)
            top = self.max_airspeed_ms
        else:
            need = np.full(np.shape(along), np.inf)
            top = self.speed_ms
        room = top**2 - across**2
        most = np.where(room > 0, along + np.sqrt(np.maximum(room, 0.0)), 0.0)
        gs = np.where(need <= top, self.speed_ms, most)
        return np.maximum(gs, 0.0)

    def airspeed(self, track_deg: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The airspeed flown on each track (m/s)."""
        along, across = self.wind.components(track_deg)
        return np.hypot(self.ground_speed(track_deg) - along, across)

    def crab_deg(self, track_deg: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The nose's heading less the track (deg, clockwise: a wind from the left turns it
        left, negative); the camera's too for a fixed wing. A multirotor keeps its camera on
        the track: 0."""
        if self.holds_ground_speed:
            return np.zeros(np.shape(track_deg), dtype=float)
        _, across = self.wind.components(track_deg)
        return -np.degrees(np.arcsin(np.clip(across / self.speed_ms, -1.0, 1.0)))

    def burn(self, track_deg: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Battery drawn per second on each track, as a share of the calm-air survey's (≥ 1)."""
        if not self.holds_ground_speed:
            return np.ones(np.shape(track_deg), dtype=float)
        ratio = rotary_power_w(self.airspeed(track_deg)) / rotary_power_w(self.speed_ms)
        return np.maximum(ratio, 1.0)

    @property
    def hover_burn(self) -> float:
        """Battery drawn per second in a turn (standing in the wind), as a share of a calm turn's."""
        if not self.holds_ground_speed:
            return 1.0
        return max(1.0, float(rotary_power_w(self.wind.speed_ms) / rotary_power_w(0.0)))

    def slowest(self) -> float:
        """The least ground speed on any track (m/s): straight into the wind."""
        return float(self.ground_speed(self.wind.from_deg))

    def most_burn(self) -> float:
        """The most battery drawn per second on any track (a share of the calm survey's)."""
        return float(self.burn(np.arange(0.0, 360.0, 0.5)).max())
