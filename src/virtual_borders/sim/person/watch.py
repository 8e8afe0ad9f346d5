"""What the person makes of the robot's motion: has it stopped, and has it ignored the dot?

The person sees only the robot's pose (map-frame metres and radians) and its LED. From the
pose they tell when it stands still (:class:`RobotWatch`), and when it has ignored a dot it
should have driven or turned to (:class:`Patience`): each time it has for ``stuck_after_s``,
their patience level rises and they remember the dot as one the robot does not see (a
sunlit tile, a shiny spot); while the robot responds again the level falls back.
"""

from __future__ import annotations

import math

from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.sim.person.profile import PersonProfile
from virtual_borders.sim.person.view import relative

__all__ = ["LEARNT_STOP_DISTANCE_M", "Patience", "RobotWatch"]

#: How far short of the dot a person expects the robot to stop (the follower's default, m).
LEARNT_STOP_DISTANCE_M = 0.6


class RobotWatch:
    """Whether the robot has stood still (moved under 2 cm, turned under 0.03 rad) for the
    profile's ``settle_s``."""

    def __init__(self, settle_s: float) -> None:
        self.settle_s = settle_s
        #: when the robot last moved (s)
        self.still_since_s = 0.0
        self._last: tuple[float, float, float] | None = None

    def update(self, now_s: float, robot: Pose2D) -> bool:
        """Watch the robot at ``now_s``; True when it has been still for ``settle_s``."""
        last = self._last
        if (
            last is None
            or math.dist((robot.x, robot.y), last[:2]) > 0.02
            or abs(wrap_angle(robot.yaw - last[2])) > 0.03
        ):
            self._last = (robot.x, robot.y, robot.yaw)
            self.still_since_s = now_s
        return now_s - self.still_since_s >= self.settle_s


class Patience:
    """The person's patience with a robot that ignores the dot (levels 0, 1, 2, 3 ...)."""

    def __init__(self, profile: PersonProfile) -> None:
        self.profile = profile
        self.level = 0
        self.mark_s = 0.0
        #: dots the robot ignored: the person avoids pointing there again (map metres)
        self.blind: list[tuple[float, float]] = []

    def reset(self, now_s: float) -> None:
        """A fresh start (the LED changed): full patience from ``now_s``."""
        self.level = 0
        self.mark_s = now_s

    def is_blind(self, xy: tuple[float, float], radius_m: float = 0.3) -> bool:
        """Whether ``xy`` is within ``radius_m`` of a dot the robot ignored before."""
        return any(math.dist(xy, b) < radius_m for b in self.blind)

    def update(
        self,
        now_s: float,
        robot: Pose2D,
        aim: tuple[float, float],
        *,
        shown: tuple[float, float] | None,
        still_since_s: float,
        turn_only: bool,
    ) -> None:
        """Raise the level when the robot, still since ``still_since_s``, has ignored for
        ``stuck_after_s`` the dot ``aim`` it should drive to (or, ``turn_only``, turn to);
        lower it while the robot keeps responding. ``shown`` is the dot last shown."""
        p = self.profile
        reach, bearing = relative(aim, robot)
        expects = abs(bearing) > 0.15 or (not turn_only and reach > LEARNT_STOP_DISTANCE_M + 0.15)
        since = max(still_since_s, self.mark_s)
        if expects and now_s - since >= p.stuck_after_s:
            self.level += 1
            self.mark_s = now_s
            if shown is not None:
                self.blind = [*self.blind[-199:], shown]
        elif self.level > 0 and now_s - self.mark_s >= 2.0 * p.stuck_after_s:
            self.level -= 1
            self.mark_s = now_s
