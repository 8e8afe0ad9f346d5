"""What the person makes of the robot's motion: has it stopped, and has it ignored the dot?

The person sees only the robot's pose (map-frame metres and radians) and its LED. From the
pose they tell when it stands still (:class:`RobotWatch`), and when it has ignored a dot it
should have driven or turned to (:class:`Patience`): each time it has for ``stuck_after_s``,
they count one more ignored dot, their patience drops a level (:class:`PatienceLevel`) and
they remember the dot as one the robot does not see (a sunlit tile, a shiny spot); while the
robot responds again, one ignored dot is forgiven every ``forgive_stuck_periods`` periods.
The thresholds are :class:`~virtual_borders.sim.person.tuning.WatchTuning`.
"""

from __future__ import annotations

import enum
import math

from virtual_borders.frames import Pose2D, wrap_angle
from virtual_borders.sim.person.belief import Beliefs
from virtual_borders.sim.person.profile import PersonProfile
from virtual_borders.sim.person.tuning import WatchTuning
from virtual_borders.sim.person.view import relative

__all__ = ["Patience", "PatienceLevel", "RobotWatch"]


class PatienceLevel(enum.IntEnum):
    """How the person shows the dot to a robot that has ignored it (ordered: less patience
    is higher)."""

    FULL = 0  # the dot as planned
    NEARER = 1  # nearer the robot and the middle of its view
    NEARER_STILL = 2  # nearer still, and more central
    GIVING_UP = 3  # "close enough": skip ahead, make the code, take any dot that will do


#: the levels by value (a tuple look-up, not the enum's call)
_LEVELS = tuple(PatienceLevel)


class RobotWatch:
    """Whether the robot has stood still (moved under ``still_move_m``, turned under
    ``still_turn_rad``) for the profile's ``settle_s``."""

    def __init__(self, settle_s: float, tuning: WatchTuning | None = None) -> None:
        self.settle_s = settle_s
        self.tuning = tuning or WatchTuning()
        #: when the robot last moved (s)
        self.still_since_s = 0.0
        self._last: tuple[float, float, float] | None = None

    def update(self, now_s: float, robot: Pose2D) -> bool:
        """Watch the robot at ``now_s``; True when it has been still for ``settle_s``."""
        last, t = self._last, self.tuning
        if (
            last is None
            or math.dist((robot.x, robot.y), last[:2]) > t.still_move_m
            or abs(wrap_angle(robot.yaw - last[2])) > t.still_turn_rad
        ):
            self._last = (robot.x, robot.y, robot.yaw)
            self.still_since_s = now_s
        return now_s - self.still_since_s >= self.settle_s


class Patience:
    """The person's patience with a robot that ignores the dot.

    ``ignored`` counts the dots the robot ignored and the person has not forgiven yet (it may
    exceed the last level); :attr:`level` is what the person makes of that count. Each dot
    counted is a lesson for :attr:`beliefs` (:meth:`Beliefs.learn`); the stop distance the
    person expects is the believed one.
    """

    def __init__(self, profile: PersonProfile, beliefs: Beliefs | None = None) -> None:
        self.profile = profile
        self.tuning = profile.tuning.watch
        self.beliefs = beliefs or profile.beliefs()
        self.ignored = 0
        self.mark_s = 0.0
        #: dots the robot ignored: the person avoids pointing there again (map metres)
        self.blind: list[tuple[float, float]] = []

    @property
    def level(self) -> PatienceLevel:
        """The patience level the ignored dots bring the person to."""
        return _LEVELS[min(self.ignored, PatienceLevel.GIVING_UP)]

    def reset(self, now_s: float) -> None:
        """A fresh start (the LED changed): full patience from ``now_s``."""
        self.ignored = 0
        self.mark_s = now_s

    def calm_to(self, level: PatienceLevel) -> None:
        """Having tried something else, the person is back at ``level``."""
        self.ignored = int(level)

    def is_blind(self, xy: tuple[float, float]) -> bool:
        """Whether ``xy`` is within ``blind_radius_m`` of a dot the robot ignored before."""
        radius = self.tuning.blind_radius_m
        return any(math.dist(xy, b) < radius for b in self.blind)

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
        """Count one more ignored dot when the robot, still since ``still_since_s``, has
        ignored for ``stuck_after_s`` the dot ``aim`` it should drive to (or, ``turn_only``,
        turn to); forgive one while the robot keeps responding. ``shown`` is the dot last
        shown."""
        p, t = self.profile, self.tuning
        reach, bearing = relative(aim, robot)
        drives = reach > self.beliefs.stop_distance_m + t.expects_drive_margin_m
        expects = abs(bearing) > t.expects_turn_rad or (not turn_only and drives)
        since = max(still_since_s, self.mark_s)
        if expects and now_s - since >= p.stuck_after_s:
            self.ignored += 1
            self.mark_s = now_s
            self.beliefs.learn()
            if shown is not None:
                first = max(len(self.blind) - t.blind_memory + 1, 0)
                self.blind = [*self.blind[first:], shown]
        elif self.ignored > 0 and now_s - self.mark_s >= t.forgive_stuck_periods * p.stuck_after_s:
            self.ignored -= 1
            self.mark_s = now_s
