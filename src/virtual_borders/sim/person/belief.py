"""What the person believes about the robot: where it sees the dot and how far short of it
it stops, and how they learn the truth.

A trained user knows the robot's view (:class:`~virtual_borders.sim.person.view.RobotView`)
and its stop distance (``tuning.watch.learnt_stop_distance_m``) from practice. A first-time
user does not: they believe the robot sees farther (``believed_reach_excess_m`` beyond the true
far reach) and wider (``believed_angle_excess_rad`` beyond the true half angles) than it does,
so a dot they show where the robot cannot see it is the robot "losing the dot"; and they
believe it drives closer to the dot than it does (``believed_stop_short_m`` less than the true
stop distance), so they lead it short. Each *lesson* (the robot stopped, or ignored a dot the
person expected it to drive or turn to, for the person's ``stuck_after_s``: one more ignored dot
in :class:`~virtual_borders.sim.person.watch.Patience`) moves every belief the fraction
``learning_rate`` of the way to the truth: after ``n`` lessons the excess is
``excess * (1 - learning_rate) ** n``.

The expert's excesses are 0: their believed view *is* the true view (the same object) and
their believed stop distance the true one, and they never change. Metres and radians.
"""

from __future__ import annotations

from dataclasses import replace

from virtual_borders.sim.person.view import RobotView

__all__ = ["Beliefs"]


class Beliefs:
    """One person's beliefs about the robot, as they learn (see the module docstring).

    Args:
        reach_excess_m: how much farther than the true ``max_reach_m`` the person believes the
            robot sees the dot (m, >= 0).
        angle_excess_rad: how much wider than each true half angle (rad, >= 0).
        stop_short_m: how much nearer to the dot than it does the person believes the robot
            stops (m, >= 0, less than ``true_stop_m``).
        learning_rate: the fraction of each excess a lesson removes (0..1).
        true_view: the robot's true view (for the marker cards, where it finds the card).
        true_stop_m: the robot's true stop distance (m).
    """

    def __init__(
        self,
        reach_excess_m: float,
        angle_excess_rad: float,
        stop_short_m: float,
        learning_rate: float,
        *,
        true_view: RobotView,
        true_stop_m: float,
    ) -> None:
        self.reach_excess_m = reach_excess_m
        self.angle_excess_rad = angle_excess_rad
        self.stop_short_m = stop_short_m
        self.learning_rate = learning_rate
        self.true_stop_m = true_stop_m
        #: lessons learnt so far
        self.lessons = 0
        self._true_view = true_view
        self._view = self._believed(true_view)

    @property
    def knows_view(self) -> bool:
        """Whether the believed view is the true one."""
        return self.reach_excess_m == 0.0 and self.angle_excess_rad == 0.0

    @property
    def true_view(self) -> RobotView:
        """The robot's true view."""
        return self._true_view

    @true_view.setter
    def true_view(self, view: RobotView) -> None:
        """A different true view (the marker person plans in the card's view)."""
        if view is not self._true_view:
            self._true_view = view
            self._view = self._believed(view)

    @property
    def view(self) -> RobotView:
        """Where the person believes the robot sees the dot (the true view itself when they
        know it)."""
        return self._view

    @property
    def stop_distance_m(self) -> float:
        """How far short of the dot the person believes the robot stops (m)."""
        if self.stop_short_m == 0.0:
            return self.true_stop_m
        return self.true_stop_m - self.stop_short_m

    def learn(self) -> None:
        """One lesson: every excess shrinks by the fraction ``learning_rate``."""
        self.lessons += 1
        if self.learning_rate == 0.0:
            return
        keep = 1.0 - self.learning_rate
        self.reach_excess_m *= keep
        self.angle_excess_rad *= keep
        self.stop_short_m *= keep
        self._view = self._believed(self._true_view)

    def _believed(self, true: RobotView) -> RobotView:
        if self.knows_view:
            return true
        return replace(
            true,
            max_reach_m=true.max_reach_m + self.reach_excess_m,
            near_half_angle_rad=true.near_half_angle_rad + self.angle_excess_rad,
            far_half_angle_rad=true.far_half_angle_rad + self.angle_excess_rad,
        )
