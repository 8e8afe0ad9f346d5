"""The simulated teaching session with marker cards instead of the laser pointer.

:class:`MarkerSimulation` is a :class:`~virtual_borders.sim.simulation.Simulation` whose
person holds marker cards: where the pointer person would put the dot, the marker person holds
the follow card above the floor point (facing the robot's camera, held low enough for the
camera to see it); where the pointer person would blink a code, the marker person turns the
card to the ``next`` or ``previous`` side (out of view for ``swap_s``) and shows it until the
LED answers; a code made again is a new showing (the card is turned away and back). The
person's buttons are not used: cards make every event.

What the person does with the card (hidden, follow side, turning, event side) is a phase of
:mod:`~virtual_borders.sim.marker_phases`, changed only through its validated table.

The card wobbles: its tilt and in-plane roll take fresh normal draws every ``wobble_time_s``,
its height varies by ``height_jitter_m``, and a thumb covers up to ``max_occlusion`` of its
lower edge. The person's hand tremor already moves the floor point.

Where the robot sees the card: a person who guides a robot with a card learns how far away
and how far to the side it still follows the card, as the pointer person has learnt where it
sees the dot (:class:`~virtual_borders.sim.person.view.RobotView`). The card, held above the
floor point, leaves the camera's view through the top of the image long before the floor
point does (with the default camera the top image row meets 0.23 m, a card's top edge held at
0.15 m, 1.55 m from the lens; a dot on the floor is seen to 2.9 m), so the card person's view
(``CardHandling.view``, :func:`card_view`) ends at 1.2 m and keeps the card's half width
inside the image at the sides; every plan of the person (where to lead the robot, how to turn
it, the keep-off sweep) is made in that view. Before this, the card person aimed where the
pointer person does, up to the pointer view's 1.6 m, where the card was found in about half
the frames (lab-03, seed 3884055042: 56 % at 1.5-1.6 m, 46 % at 1.6-1.7 m, 100 % under
1.4 m): the robot stopped and started, the person took it for stuck and gave up leading it
behind the border's start, and recording began 1.2 m from the start.

Arm's height: with the default camera (0.5 m high, pitched 0.6 rad down) nothing above the
camera is ever in view, so ``height_m`` must be low (held low, about knee height or below) for
the robot to see the card; a higher card is simply not seen, as on a real robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from virtual_borders.detection.aruco import MarkerConfig, MarkerRole
from virtual_borders.detection.camera import CameraMount
from virtual_borders.errors import ConfigError
from virtual_borders.frames import Pose2D
from virtual_borders.interaction.events import Event
from virtual_borders.sim.marker_card import CardConfig, CardPose, card_facing_camera, draw_card
from virtual_borders.sim.marker_phases import CardCue, CardMachine, CardPhase
from virtual_borders.sim.person import PersonProfile
from virtual_borders.sim.person.codes import Code
from virtual_borders.sim.person.view import RobotView
from virtual_borders.sim.render import CameraConfig
from virtual_borders.sim.robot import RobotConfig
from virtual_borders.sim.scenario import Scenario
from virtual_borders.sim.simulation import Simulation
from virtual_borders.teaching.protocols import SensorFrame

__all__ = ["CardHandling", "CardPopulation", "MarkerSimulation", "card_view", "held_card"]

#: the key of the cards' own random stream beside the run's seed ("MK"): the person, robot
#: and camera draw exactly as in a pointer run with the same seed
_CARD_STREAM = 0x4D4B
#: the card's horizontal distance from the camera is at least this in the facing angle (m):
#: a card right above the lens still gets a defined lean
_MIN_FACING_DISTANCE_M = 1e-6


def card_view() -> RobotView:
    """Where the robot sees a card held at the default height (0.15 m), as a person who
    guides it with cards knows it: 0.45-1.2 m from its centre, within 0.4 rad of its heading
    (measured with the default camera and detector, every wobble within two standard
    deviations: ``tests/sim/test_marker_sim.py``). Beyond about 1.45 m the card's top leaves
    the image; at 0.55 rad close in (the pointer view's) half the card is out at the side."""
    return RobotView(
        min_reach_m=0.45,
        near_reach_m=0.65,
        max_reach_m=1.2,
        near_half_angle_rad=0.4,
        far_half_angle_rad=0.4,
    )


@dataclass(frozen=True, slots=True)
class CardPopulation:
    """How first-time users differ in handling the cards around :meth:`CardHandling.novice`:
    the log-normal spread (sigma of the log, no unit) of each drawn value.

    Attributes:
        tilt_sigma: how much a hand wobbles differs by a factor of about 1.4 either way.
        occlusion_sigma: how much thumb covers the card differs as much ...
        occlusion_max: ... but nobody covers more than this fraction of its height (a card
            half covered is no card: ``max_occlusion`` must stay below 0.5).
        swap_sigma: how long turning the card takes differs by about a third.
        lift_sigma: how often a person lifts the card out of view differs most (a factor of
            about 2), as the pointer people's hesitation rates do.
    """

    tilt_sigma: float = 0.35
    occlusion_sigma: float = 0.35
    occlusion_max: float = 0.45
    swap_sigma: float = 0.3
    lift_sigma: float = 0.6


@dataclass(frozen=True, slots=True)
class CardHandling:
    """How the simulated person holds the marker cards (metres, radians, seconds).

    Attributes:
        card: the printed cards (marker side must match ``markers.side_m``).
        markers: which id each card carries.
        height_m: the card centre's height above the floor (m).
        height_jitter_m: std of the height's variation (m).
        tilt_rad: the card leans back by this on top of facing the camera (rad).
        tilt_jitter_rad, roll_jitter_rad: std of the card's tilt and in-plane roll (rad).
        wobble_time_s: how often tilt, roll, height and occlusion change (s).
        max_occlusion: the thumb covers up to this fraction of the card's height.
        swap_s: turning the card to another id hides it this long (s).
        lift_rate_hz: how often (per second) the person lifts the card out of the camera's
            view, holding it at ``lift_height_m`` for ``lift_duration_s`` (a novice's
            difficulty with markers: the camera sees only low cards).
        lift_height_m, lift_duration_s: where (m) and how long (s) a lifted card is held.
        min_height_m: the card is never held lower than this (m): lower, it would touch the
            floor (the height jitter's normal draws are cut off here).
        view: where the person knows the robot sees the card (:func:`card_view`); the
            person's plans use it instead of the pointer's view.
    """

    card: CardConfig = field(default_factory=lambda: CardConfig(0.12, 0.16))
    markers: MarkerConfig = field(default_factory=lambda: MarkerConfig(side_m=0.12))
    height_m: float = 0.15
    height_jitter_m: float = 0.02
    tilt_rad: float = 0.0
    tilt_jitter_rad: float = 0.15
    roll_jitter_rad: float = 0.1
    wobble_time_s: float = 0.3
    max_occlusion: float = 0.1
    swap_s: float = 0.6
    lift_rate_hz: float = 0.0
    lift_height_m: float = 0.8
    lift_duration_s: float = 1.5
    min_height_m: float = 0.05
    view: RobotView = field(default_factory=card_view)

    @classmethod
    def novice(cls) -> CardHandling:
        """A first-time user: a shakier card, more thumb, slower turns, lifting it at times."""
        return cls(
            height_jitter_m=0.04,
            tilt_jitter_rad=0.3,
            roll_jitter_rad=0.2,
            max_occlusion=0.2,
            swap_s=1.5,
            lift_rate_hz=0.05,
        )

    @classmethod
    def sample(
        cls, rng: np.random.Generator, population: CardPopulation | None = None
    ) -> CardHandling:
        """A first-time user drawn around :meth:`novice` (log-normal spreads, see
        :class:`CardPopulation`)."""
        base, n = cls.novice(), population or CardPopulation()

        def spread(value: float, sigma: float) -> float:
            return float(value * math.exp(sigma * rng.standard_normal()))

        # keyword arguments are evaluated in order: the draws from rng keep this order
        return replace(
            base,
            tilt_jitter_rad=spread(base.tilt_jitter_rad, n.tilt_sigma),
            max_occlusion=min(spread(base.max_occlusion, n.occlusion_sigma), n.occlusion_max),
            swap_s=spread(base.swap_s, n.swap_sigma),
            lift_rate_hz=spread(base.lift_rate_hz, n.lift_sigma),
        )

    def __post_init__(self) -> None:
        if abs(self.card.marker_side_m - self.markers.side_m) > 1e-9:
            raise ConfigError("the card's marker_side_m must equal markers.side_m")
        if not 0 <= self.max_occlusion < 0.5:
            raise ConfigError("max_occlusion must lie in [0, 0.5)")
        if not self.wobble_time_s > 0 or not self.swap_s >= 0:
            raise ConfigError("wobble_time_s must be positive and swap_s not negative")
        if not self.lift_rate_hz >= 0 or not self.lift_duration_s >= 0:
            raise ConfigError("lift_rate_hz and lift_duration_s must not be negative")
        if not self.min_height_m > 0:
            raise ConfigError("min_height_m must be positive")


def held_card(
    robot: Pose2D,
    floor_xy: tuple[float, float],
    mount: CameraMount,
    *,
    height_m: float,
    tilt_rad: float = 0.0,
    roll_rad: float = 0.0,
) -> CardPose:
    """The card a person holds ``height_m`` above the map floor point ``floor_xy`` (m),
    turned to face the robot's camera and leant back by the camera's elevation seen from the
    card, then by ``tilt_rad`` more and turned by ``roll_rad`` in its plane (rad)."""
    base = robot.inverse_transform_points(np.array([floor_xy]))[0]
    distance = math.hypot(base[0] - mount.x_m, base[1] - mount.y_m)
    facing = math.atan2(mount.z_m - height_m, max(distance, _MIN_FACING_DISTANCE_M))
    return card_facing_camera(
        (float(base[0]), float(base[1])),
        height_m,
        mount,
        tilt_rad=facing + tilt_rad,
        roll_rad=roll_rad,
    )


@dataclass(frozen=True, slots=True)
class _Wobble:
    until_s: float
    tilt_rad: float
    roll_rad: float
    height_m: float
    occlusion: float


class MarkerSimulation(Simulation):
    """A :class:`Simulation` with marker cards; ``handling`` says how they are held. The
    other arguments are :class:`Simulation`'s; the frames show the card, no laser spot."""

    def __init__(
        self,
        scenario: Scenario,
        profile: PersonProfile | None = None,
        seed: int = 0,
        *,
        handling: CardHandling | None = None,
        start_index: int = 0,
        frame_rate_hz: float = 15.0,
        robot: RobotConfig | None = None,
        camera: CameraConfig | None = None,
        borders: Sequence[str | int] | None = None,
        max_duration_s: float = 900.0,
    ) -> None:
        self.handling = handling or CardHandling()
        # the cards' own generator: the person, robot and camera draw as in a pointer run
        self._card_rng = np.random.default_rng([seed, _CARD_STREAM])
        self._card = CardMachine()
        self._code: Code | None = None  # the code the card phases last saw
        self._wobble: _Wobble | None = None
        self._lifted_until_s = -1.0
        #: (time s, marker id or None) of the card shown in each frame
        self.cards: list[tuple[float, int | None]] = []
        super().__init__(
            scenario,
            profile,
            seed,
            start_index=start_index,
            frame_rate_hz=frame_rate_hz,
            robot=robot,
            camera=camera,
            borders=borders,
            max_duration_s=max_duration_s,
        )

    def _person_step(self) -> None:
        """The person's step, planned in the view where the robot sees the card."""
        floor = self.person.floor
        if floor.true_view is not self.handling.view:
            floor.true_view = self.handling.view
        super()._person_step()

    @property
    def card_phase(self) -> CardPhase:
        """What the person is doing with the card (as of the last :meth:`shown_card`)."""
        return self._card.phase

    def shown_card(self) -> tuple[int, tuple[float, float]] | None:
        """The id shown now and the map floor point under the card, or None."""
        phase = self._update_card_phase()
        cfg = self.handling.markers
        if phase is CardPhase.FOLLOW and self.spot is not None:
            return cfg.follow_id, self.spot
        code, where = self._code, self.person.held_spot
        if phase is not CardPhase.EVENT or code is None or where is None:
            return None
        role = MarkerRole.NEXT if code.event is Event.NEXT else MarkerRole.PREVIOUS
        return cfg.marker_id(role), where

    def _update_card_phase(self) -> CardPhase:
        """Fire the cues of what changed in the person's plan since the last frame."""
        machine, code = self._card, self.person.coder.active
        if code is not self._code:
            self._code = code
            machine.fire(CardCue.CODE_ENDED if code is None else CardCue.CODE_BEGUN)
        turned = code is not None and self.clock_s - code.started_s >= self.handling.swap_s
        if machine.phase is CardPhase.TURNING and turned:
            machine.fire(CardCue.TURNED)
        if machine.phase in (CardPhase.FOLLOW, CardPhase.HIDDEN):
            machine.fire(CardCue.DOT_LOST if self.spot is None else CardCue.DOT_BACK)
        return machine.phase

    def sense(self) -> SensorFrame:
        """Render the camera's view with the card (if any is shown) and no laser spot."""
        bgr, depth = self.renderer.render(self.robot.true_pose, None, self._rng_camera)
        shown = self.shown_card()
        self.cards.append((self.clock_s, None if shown is None else shown[0]))
        if shown is not None:
            self._draw(bgr, depth, *shown)
        return SensorFrame(
            stamp_s=self.clock_s,
            bgr=bgr,
            depth=depth,
            camera_info=self.renderer.info,
            mount=self.renderer.mount,
            pose=self.robot.estimated_pose,
        )

    def button_events(self) -> Sequence[Event]:
        """The marker person makes every event with a card: no buttons."""
        super().button_events()
        return []

    def _draw(
        self,
        bgr: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.uint16],
        marker_id: int,
        xy: tuple[float, float],
    ) -> None:
        h, mount = self.handling, self.renderer.mount
        wobble = self._current_wobble()
        pose = held_card(
            self.robot.true_pose,
            xy,
            mount,
            height_m=wobble.height_m,
            tilt_rad=h.tilt_rad + wobble.tilt_rad,
            roll_rad=wobble.roll_rad,
        )
        draw_card(
            bgr,
            depth,
            self.renderer.info,
            mount,
            pose,
            marker_id=marker_id,
            config=h.card,
            occlusion=wobble.occlusion,
        )

    def _current_wobble(self) -> _Wobble:
        w = self._wobble
        if w is not None and self.clock_s < w.until_s:
            return w
        h, rng = self.handling, self._card_rng
        if rng.random() < h.lift_rate_hz * h.wobble_time_s:
            self._lifted_until_s = self.clock_s + h.lift_duration_s
        height = h.height_m + float(rng.normal(0.0, h.height_jitter_m))
        if self.clock_s < self._lifted_until_s:
            height = h.lift_height_m
        self._wobble = _Wobble(
            self.clock_s + h.wobble_time_s,
            float(rng.normal(0.0, h.tilt_jitter_rad)),
            float(rng.normal(0.0, h.roll_jitter_rad)),
            max(h.min_height_m, height),
            float(rng.uniform(0.0, h.max_occlusion)),
        )
        return self._wobble
