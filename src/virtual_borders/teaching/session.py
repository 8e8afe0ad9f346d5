"""The teaching run of the paper as one robot-agnostic object.

:class:`TeachingSession` takes RGB-D frames with the robot's estimated pose and button events;
it detects the laser spot, decodes blink codes, drives the state machine, follows the spot,
records the pose history X_a:b in Record, keeps the last spot L* in Keep Off, and on commit adds
the border to the :class:`~virtual_borders.borders.BorderLayer`. It returns the velocity
command for each frame. The simulator and the ROS 2 node both drive this same code.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from virtual_borders.borders import (
    Border,
    BorderConfig,
    BorderLayer,
    apply_border,
    chain_length_m,
    make_border,
    polygonal_chain,
)
from virtual_borders.borders.warning import (
    AreaWarning,
    AreaWarningConfig,
    area_warning,
    not_closed_warning,
)
from virtual_borders.control import STOP, FollowerConfig, SpotFollower, VelocityCommand
from virtual_borders.detection import (
    DetectorConfig,
    LaserSpotDetector,
    SpotDetection,
    locate_spot,
)
from virtual_borders.detection.temporal import FixedPointFilter, TemporalConfig
from virtual_borders.errors import BorderError, ConfigError
from virtual_borders.interaction import (
    Action,
    Beep,
    BlinkCodeConfig,
    BlinkDecoder,
    Event,
    Feedback,
    Guard,
    Guards,
    TeachingState,
    TeachingStateMachine,
    Transition,
)
from virtual_borders.maps import OccupancyGrid
from virtual_borders.teaching.protocols import PixelRect, SensorFrame

if TYPE_CHECKING:
    from virtual_borders.detection.verify import Verifier
    from virtual_borders.teaching.devices import GuidanceDevice

__all__ = [
    "CommittedBorder",
    "SpotObservation",
    "TeachingConfig",
    "TeachingSession",
    "not_closed_warning",
]

_LOG = logging.getLogger(__name__)


@dataclass(frozen=True)
class TeachingConfig:
    """Every setting of a teaching run; each nested config has its own defaults and units.

    Attributes:
        frame_timeout_s: the robot is stopped when no frame arrived for this long (s).
        min_record_length_m: a recording shorter than this cannot become a border (m).
        use_blink_codes: decode blink codes from the spot (buttons always work).
        search_window_timeout_s: the detector searches near the last spot while it was seen
            within this time (s); set 0 to always search the whole frame.
        temporal: the rule refusing candidates fixed to the world while the robot moves
            (:mod:`virtual_borders.detection.temporal`).
        area_warning: a committed border keeping off more than this share of the map's free
            space is warned about (the web page's and ``vborders teach``'s rule).
    """

    detector: DetectorConfig = field(default_factory=DetectorConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    blink: BlinkCodeConfig = field(default_factory=BlinkCodeConfig)
    borders: BorderConfig = field(default_factory=BorderConfig)
    temporal: TemporalConfig = field(default_factory=TemporalConfig)
    area_warning: AreaWarningConfig = field(default_factory=AreaWarningConfig)
    frame_timeout_s: float = 0.3
    min_record_length_m: float = 0.5
    use_blink_codes: bool = True
    search_window_timeout_s: float = 0.5

    def __post_init__(self) -> None:
        if not self.frame_timeout_s > 0:
            raise ConfigError("frame_timeout_s must be positive")
        if not self.min_record_length_m >= 0:
            raise ConfigError("min_record_length_m must not be negative")
        if not self.search_window_timeout_s >= 0:
            raise ConfigError("search_window_timeout_s must not be negative")


@dataclass(frozen=True, slots=True)
class SpotObservation:
    """Where the laser spot was seen: ``stamp_s``, map-frame and base-frame metres, pixel."""

    stamp_s: float
    map_xyz: tuple[float, float, float]
    base_xyz: tuple[float, float, float]
    pixel: tuple[float, float]


@dataclass(frozen=True, slots=True)
class CommittedBorder:
    """A border this session committed, with the time spent teaching it in Record (s), a
    warning when it did not come out as the person most likely meant (else None), and the
    large-area warning when it keeps off more of the map than ``config.area_warning`` allows
    (else None)."""

    border: Border
    record_time_s: float
    committed_at_s: float
    warning: str | None = None
    area_warning: AreaWarning | None = None


class TeachingSession:
    """One robot's teaching process; call :meth:`process_frame` for every RGB-D frame.

    ``device`` replaces the laser pointer (detector and blink codes) by another
    :class:`~virtual_borders.teaching.devices.GuidanceDevice`, e.g. marker cards.
    ``verifier`` replaces the shipped verification model when ``config.detector.verify`` is
    on (e.g. one from a detector config file). ``log_warnings`` false: the warnings about
    committed borders go to the warning listeners and :attr:`committed` only, not to the
    Python log (a batch of simulated runs records them per run instead of printing them).
    """

    def __init__(
        self,
        prior: OccupancyGrid,
        feedback: Feedback,
        config: TeachingConfig | None = None,
        borders: Sequence[Border] = (),
        *,
        device: GuidanceDevice | None = None,
        verifier: Verifier | None = None,
        log_warnings: bool = True,
    ) -> None:
        self.config = config or TeachingConfig()
        self._log_warnings = log_warnings
        self._device = device
        self._feedback = feedback
        self._layer = BorderLayer(prior, borders, self.config.borders)
        self._detector = LaserSpotDetector(self.config.detector, verifier)
        self._fixed_points = FixedPointFilter(self.config.temporal)
        self._follower = SpotFollower(self.config.follower)
        self._decoder = BlinkDecoder(self.config.blink)
        self._machine = TeachingStateMachine(feedback)
        self._listeners: list[Callable[[BorderLayer], None]] = []
        self._warning_listeners: list[Callable[[str], object]] = []
        self._recording: list[tuple[float, float, float, float]] = []
        self._record_time_s = 0.0
        self._state_since_s: float | None = None
        self._keep_off_spot: tuple[float, float] | None = None
        self._last_frame_s: float | None = None
        self.last_spot: SpotObservation | None = None
        self.last_detection: SpotDetection | None = None
        self.committed: list[CommittedBorder] = []
        self.transitions: list[tuple[float, Transition]] = []
        #: why the last event was refused (the error beep), for logs and the robot's buttons;
        #: None when it was carried out
        self.refusal: str | None = None
        self._border_problem: str | None = None

    # -- what the outside sees ---------------------------------------------------------------
    @property
    def state(self) -> TeachingState:
        return self._machine.state

    @property
    def layer(self) -> BorderLayer:
        return self._layer

    @property
    def posterior(self) -> OccupancyGrid:
        return self._layer.posterior

    @property
    def recording(self) -> npt.NDArray[np.float64]:
        """The pose history recorded so far, (N, 4): t (s), x, y (m), yaw (rad), map frame."""
        return np.array(self._recording, dtype=np.float64).reshape(-1, 4)

    def add_listener(self, callback: Callable[[BorderLayer], None]) -> None:
        """Call ``callback(layer)`` after every change of the border layer."""
        self._listeners.append(callback)

    def add_warning_listener(self, callback: Callable[[str], object]) -> None:
        """Call ``callback(text)`` with each warning about a committed border (a recording
        that did not close, :func:`~virtual_borders.borders.not_closed_warning`; a keep-off
        area over ``config.area_warning``'s share of the free space,
        :func:`~virtual_borders.borders.area_warning`), e.g. to log it where the Python log is
        not seen (the ROS node's logger)."""
        self._warning_listeners.append(callback)

    def warn(self, text: str) -> None:
        """Log the warning ``text`` (unless the session was made with ``log_warnings``
        false) and give it to every warning listener."""
        if self._log_warnings:
            _LOG.warning(text)
        for callback in self._warning_listeners:
            callback(text)

    def set_borders(self, borders: Sequence[Border]) -> None:
        """Replace the taught borders (an outside change, e.g. from the border store) and
        recompute the posterior from the prior; listeners are told."""
        self._layer = BorderLayer(self._layer.prior, borders, self.config.borders)
        ids = {b.id for b in borders}
        self.committed = [c for c in self.committed if c.border.id in ids]
        self._notify()

    def set_prior(self, prior: OccupancyGrid) -> None:
        """A (new) prior map arrived: re-apply the taught borders to it."""
        self._layer = BorderLayer(prior, self._layer.borders, self.config.borders)
        self._notify()

    # -- inputs ------------------------------------------------------------------------------
    def process_frame(self, frame: SensorFrame) -> VelocityCommand:
        """Run detection, blink decoding, the state machine, recording and following."""
        now = frame.stamp_s
        self._last_frame_s = now
        if self._state_since_s is None:
            self._state_since_s = now
        if self._device is not None:
            return self._process_device_frame(self._device, frame)
        detection = self._detect(frame)
        if self.config.use_blink_codes:
            for event in self._decoder.update(now, detection is not None):
                self.handle_event(event, now)
        spot_base: tuple[float, float] | None = None
        if detection is not None:
            observation = self._locate(frame, detection)
            if observation is not None:
                self.last_spot = observation
                spot_base = (observation.base_xyz[0], observation.base_xyz[1])
                if self.state is TeachingState.KEEP_OFF:
                    self._keep_off_spot = (observation.map_xyz[0], observation.map_xyz[1])
        if self.state is TeachingState.RECORD and frame.pose.is_finite():
            self._recording.append((now, frame.pose.x, frame.pose.y, frame.pose.yaw))
        return self._follower.update(spot_base, now, self._machine.follow_mode)

    def handle_event(self, event: Event, now_s: float) -> Transition:
        """A ``next`` or ``previous`` from a blink code, a button or a service."""
        transition = self._machine.handle(event, self._guards())
        self.transitions.append((now_s, transition))
        self.refusal = self._refusal(transition) if Action.REJECT in transition.actions else None
        for action in transition.actions:
            self._carry_out(action, now_s)
        if transition.target is not transition.source:
            self._account_time(transition.source, now_s)
            self._follower.reset()
        return transition

    def undo_last(self, now_s: float) -> Border | None:
        """Remove the last committed border (as ``previous`` in Start); None if there is none."""
        if not self._layer.borders:
            return None
        border = self._layer.undo()
        self.committed = [c for c in self.committed if c.border.id != border.id]
        self._notify()
        return border

    def remove_border(self, border_id: str) -> Border:
        """Remove one border by id (BorderError if unknown) and recompute the posterior."""
        border = self._layer.remove(border_id)
        self.committed = [c for c in self.committed if c.border.id != border_id]
        self._notify()
        return border

    def watchdog(self, now_s: float) -> VelocityCommand | None:
        """STOP when no frame has arrived for ``frame_timeout_s``; otherwise None."""
        if self._last_frame_s is None or now_s - self._last_frame_s >= self.config.frame_timeout_s:
            self._follower.reset()
            return STOP
        return None

    def halt(self) -> VelocityCommand:
        """The robot was stopped from outside (stale input, deactivation): reset the follower
        so that the next command starts from rest; returns STOP."""
        self._follower.reset()
        return STOP

    # -- internals ---------------------------------------------------------------------------
    def _process_device_frame(self, device: GuidanceDevice, frame: SensorFrame) -> VelocityCommand:
        """:meth:`process_frame` with another device: it gives the point and the events."""
        frame.complete()  # another device reads the frame its own way
        reading = device.observe(frame)
        for event in reading.events:
            self.handle_event(event, frame.stamp_s)
        point = reading.point
        if point is not None:
            self.last_spot = point
            if self.state is TeachingState.KEEP_OFF:
                self._keep_off_spot = (point.map_xyz[0], point.map_xyz[1])
        if self.state is TeachingState.RECORD and frame.pose.is_finite():
            self._recording.append((frame.stamp_s, frame.pose.x, frame.pose.y, frame.pose.yaw))
        base = None if point is None else (point.base_xyz[0], point.base_xyz[1])
        return self._follower.update(base, frame.stamp_s, self._machine.follow_mode)

    def _detect(self, frame: SensorFrame) -> SpotDetection | None:
        near = None
        last = self.last_detection
        if (
            last is not None
            and self.last_spot is not None
            and frame.stamp_s - self.last_spot.stamp_s <= self.config.search_window_timeout_s
        ):
            near = (last.u, last.v)
        reads = None if near is None else self._read_rect(frame, near)
        if reads is None:
            frame.complete()
        else:
            frame.ensure(reads)
        detection = self._pick(frame, near)
        if detection is None and near is not None:
            # The window may have lost a fast-moving spot: one full-frame try before giving up.
            frame.complete()
            detection = self._pick(frame, None)
        if detection is not None:
            self.last_detection = detection
        return detection

    def _read_rect(self, frame: SensorFrame, near: tuple[float, float]) -> PixelRect | None:
        """The pixels that a detection searching the window around ``near`` reads, and
        locating what it finds (the read contract, :mod:`~virtual_borders.teaching.
        protocols`): what the detector says it reads (``WindowedDetector.reads``: its
        window and the depth windows round a candidate, which also cover the fixed-point
        filter's and this session's ``locate_spot`` round a detection inside the window);
        None (the whole frame) for a detector that may read anywhere."""
        reads = self._detector.reads(frame.bgr.shape[:2], near)
        if reads is None:
            return None
        x0, y0, x1, y1 = reads
        return PixelRect(y0, y1, x0, x1)

    def _pick(self, frame: SensorFrame, near: tuple[float, float] | None) -> SpotDetection | None:
        """The detector's best candidate that is not fixed to the world (a glint, an LED)."""
        found = self._detector.candidates(frame.bgr, frame.depth, frame.camera_info, near=near)
        return self._fixed_points.choose(
            found,
            frame.stamp_s,
            depth=frame.depth,
            camera_info=frame.camera_info,
            mount=frame.mount,
            pose=frame.pose,
        )

    def _locate(self, frame: SensorFrame, detection: SpotDetection) -> SpotObservation | None:
        if frame.depth is None:
            return None
        # the fixed-point filter has just located the detection it chose, with these arguments
        location = self._fixed_points.location(detection)
        if location is None:
            location = locate_spot(
                detection, frame.depth, frame.camera_info, frame.mount, frame.pose
            )
        if location is None:
            return None
        m, b = location.map, location.base
        return SpotObservation(
            frame.stamp_s,
            (float(m[0]), float(m[1]), float(m[2])),
            (float(b[0]), float(b[1]), float(b[2])),
            (detection.u, detection.v),
        )

    def _recording_length_m(self) -> float:
        if len(self._recording) < 2:
            return 0.0
        chain = polygonal_chain(self.recording[:, 1:3], self._layer.prior.resolution)
        return chain_length_m(chain)

    def _candidate_border(self) -> Border | None:
        if self._keep_off_spot is None or len(self._recording) < 2:
            return None
        try:
            border = make_border(
                self.recording[:, 1:3],
                self._keep_off_spot,
                self._layer.prior.resolution,
                self.config.borders,
            )
            apply_border(
                self._layer.posterior, border, self.config.borders, prior=self._layer.prior
            )
        except BorderError as exc:
            self._border_problem = str(exc)
            return None
        self._border_problem = None
        return border

    def _refusal(self, transition: Transition) -> str:
        """Why ``transition`` (a refused event) was refused, in words."""
        if transition.guard is Guard.NO_BORDERS:
            return "there is no border to undo"
        if transition.guard is Guard.RECORDING_NOT_BORDER:
            length = self._recording_length_m()
            least = self.config.min_record_length_m
            return f"the recording is {length:.2f} m long, shorter than {least:.2f} m"
        if self._keep_off_spot is None:
            return "no keep-off spot seen in Keep Off yet"
        return f"the keep-off spot gives no border: {self._border_problem}"

    def _guards(self) -> Guards:
        state = self.state
        return Guards(
            recording_is_border=(
                state is TeachingState.RECORD
                and self._recording_length_m() >= max(self.config.min_record_length_m, 1e-9)
            ),
            has_keep_off_spot=(
                state is TeachingState.KEEP_OFF and self._candidate_border() is not None
            ),
            has_borders=bool(self._layer.borders),
        )

    def _carry_out(self, action: Action, now_s: float) -> None:
        if action is Action.START_RECORDING:
            self._recording.clear()
            self._record_time_s = 0.0
            self._keep_off_spot = None
        elif action is Action.DISCARD_RECORDING:
            self._recording.clear()
            self._record_time_s = 0.0
        elif action is Action.FREEZE_RECORDING:
            self._keep_off_spot = None
        elif action is Action.COMMIT_BORDER:
            self._commit(now_s)
        elif action is Action.UNDO_BORDER:
            self.undo_last(now_s)
        # RESUME_RECORDING keeps the recording; REJECT changes nothing.

    def _commit(self, now_s: float) -> None:
        border = self._candidate_border()
        if border is None:  # guarded against; kept for safety if the map changed meanwhile
            return
        self._layer.add(border)
        warning = not_closed_warning(border, self.config.borders)
        if warning is not None:
            self.warn(warning)
            self._feedback.beep(Beep.NOT_CLOSED)
        large = area_warning(self._layer.results[-1], self.config.area_warning)
        if large is not None:
            self.warn(f"border {border.id}: {large.message}")
        self.committed.append(CommittedBorder(border, self._record_time_s, now_s, warning, large))
        self._recording.clear()
        self._keep_off_spot = None
        self._notify()

    def _account_time(self, left_state: TeachingState, now_s: float) -> None:
        since = self._state_since_s if self._state_since_s is not None else now_s
        if left_state is TeachingState.RECORD:
            self._record_time_s += max(0.0, now_s - since)
        self._state_since_s = now_s

    def _notify(self) -> None:
        for callback in self._listeners:
            callback(self._layer)
