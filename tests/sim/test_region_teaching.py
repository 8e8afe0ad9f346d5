"""The read contract holds: a teaching run on region-rendered frames whose unrendered pixels
are poison (laser-spot look-alikes, depth holes) gives exactly the run on whole frames:
every command, detection, recorded pose, state change and border.

The poison is what a read outside the rendered pixels would see: red discs with white cores
(spots the detector finds, as the control test shows) on a dark ground, and depth 0 (holes,
which change any robust depth read there)."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from virtual_borders.detection import LaserSpotDetector, SpotDetection
from virtual_borders.evaluation.experiments import multi_user_specs, single_user_specs
from virtual_borders.evaluation.runs import RunSpec, _simulated_session
from virtual_borders.sim import load_scenario
from virtual_borders.sim.render.region import RegionFrame
from virtual_borders.sim.simulation import Simulation
from virtual_borders.teaching import run_teaching
from virtual_borders.teaching.protocols import PixelRect, SensorFrame

H, W = 480, 640
PITCH_PX = 24  # the poison's spots, one per square of this side


def poison() -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint16]]:
    """Colour and depth for the pixels not rendered: spot look-alikes and holes."""
    bgr = np.full((H, W, 3), 30, np.uint8)
    for v in range(PITCH_PX // 2, H, PITCH_PX):
        for u in range(PITCH_PX // 2, W, PITCH_PX):
            cv2.circle(bgr, (u, v), 4, (40, 40, 250), -1)
            cv2.circle(bgr, (u, v), 1, (255, 255, 255), -1)
    return bgr, np.zeros((H, W), np.uint16)


@dataclasses.dataclass
class Outcome:
    commands: list[tuple[float, float]]
    poses: list[tuple[float, float, float]]
    spots: npt.NDArray[np.float64]
    states: list[str]
    detections: list[SpotDetection | None]
    recording: list[list[float]]
    transitions: list[tuple[float, str, str]]
    borders: list[tuple[str, list[list[float]], tuple[float, float]]]
    rendered: list[float]  # each frame's share of pixels rendered


def _run(spec: RunSpec, region: bool) -> Outcome:
    """``spec``'s run as ``evaluation.runs.teach`` makes it, on region-rendered frames
    poisoned where unrendered, or on whole frames."""
    sim, session, _ = _simulated_session(spec, load_scenario(spec.scenario), region)
    sim.renderer.unrendered = poison()
    detections: list[SpotDetection | None] = []
    rendered: list[float] = []
    last: list[SensorFrame] = []
    sense = sim.sense

    def watched() -> SensorFrame:
        if last:  # the frame before has been read by now
            fill = last[0].fill
            rendered.append(fill.rendered_px / (H * W) if isinstance(fill, RegionFrame) else 1.0)
        last[:] = [sense()]
        return last[0]

    sim.sense = watched  # type: ignore[method-assign]
    log = run_teaching(
        sim,
        session,
        done=lambda: sim.done,
        clock=lambda: sim.clock_s,
        max_duration_s=spec.max_duration_s,
        on_frame=lambda _: detections.append(session.last_detection),
    )
    return Outcome(
        log.commands,
        log.poses,
        log.spots_array(),
        [s.value for s in log.states],
        detections,
        session.recording.tolist(),
        [(t, tr.source.value, tr.target.value) for t, tr in session.transitions],
        [(b.kind.value, b.points.tolist(), b.keep_off) for b in session.layer.borders],
        rendered,
    )


def _same_run(spec: RunSpec) -> list[float]:
    """Both runs of ``spec`` give the same outcome; the region run's rendered shares."""
    region, whole = _run(spec, True), _run(spec, False)
    assert region.commands == whole.commands
    assert region.poses == whole.poses
    assert np.array_equal(region.spots, whole.spots, equal_nan=True)
    assert region.states == whole.states
    assert region.detections == whole.detections
    assert region.recording == whole.recording
    assert region.transitions == whole.transitions
    assert region.borders == whole.borders
    assert whole.rendered == [1.0] * len(whole.rendered)
    return region.rendered


def _expert(scenario: str, seconds: float) -> RunSpec:
    (spec,) = single_user_specs(runs=1, scenarios=[scenario])
    return dataclasses.replace(spec, max_duration_s=seconds)


def _both_paths(shares: list[float]) -> None:
    """The run took the window (a small share rendered) and the whole frame."""
    assert sum(s < 0.2 for s in shares) > len(shares) // 4
    assert any(s == 1.0 for s in shares[1:])


def test_an_expert_run_on_poisoned_region_frames_is_the_whole_frame_run() -> None:
    _both_paths(_same_run(_expert("lab-01", 20.0)))


def test_a_novice_run_on_poisoned_region_frames_is_the_whole_frame_run() -> None:
    novice = dataclasses.replace(multi_user_specs(users=1)[0], max_duration_s=20.0)
    _both_paths(_same_run(novice))


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["lab-01", "lab-10"])
def test_whole_expert_runs_on_poisoned_region_frames(scenario: str) -> None:
    spec = _expert(scenario, 600.0)
    shares = _same_run(spec)
    _both_paths(shares)


def test_the_poison_would_change_a_detection_if_read() -> None:
    """Control: on a region frame read whole without completing it, the detector finds the
    poison's spots; completed, only the frame's own."""
    sim = Simulation(load_scenario("lab-01"), region_rendering=True)
    sim.renderer.unrendered = poison()
    frame = sim.sense()
    frame.ensure(PixelRect(200, 360, 240, 400))
    detector = LaserSpotDetector()
    read_early = detector.candidates(frame.bgr, None, frame.camera_info)
    at_poison = [
        d
        for d in read_early
        if abs(d.u % PITCH_PX - PITCH_PX // 2) < 0.5 and abs(d.v % PITCH_PX - PITCH_PX // 2) < 0.5
    ]
    assert len(at_poison) >= 100
    frame.complete()
    whole = Simulation(load_scenario("lab-01")).sense()
    assert np.array_equal(frame.bgr, whole.bgr)
    assert detector.candidates(frame.bgr, None, frame.camera_info) == detector.candidates(
        whole.bgr, None, whole.camera_info
    )
