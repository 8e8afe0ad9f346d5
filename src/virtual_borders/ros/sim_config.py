"""What ``vborders ros sim`` runs (:class:`SimNodeConfig`), apart from the node itself.

Plain Python (no rclpy): the CLI builds its ``ros sim`` options from this dataclass
(:mod:`virtual_borders.cli.options`) without loading the ROS 2 wheels.
"""

from __future__ import annotations

from dataclasses import dataclass

from virtual_borders.errors import ConfigError
from virtual_borders.teaching.device_kind import DeviceKind

__all__ = ["SimNodeConfig"]


@dataclass(frozen=True)
class SimNodeConfig:
    """What ``vborders ros sim`` runs.

    Attributes:
        scenario: scenario name or YAML path (``vborders sim scenarios``).
        seed: the simulation's seed (person, noise, rendering).
        profile: the simulated person's profile (expert, novice).
        start_index: which of the scenario's start poses the robot starts from.
        speed: simulated seconds per wall second (1.0: real time; other values only ideal).
        cmd_timeout_s: the robot stops when no command arrived for this long (wall s).
        max_duration_s: simulated time after which the person gives up (s).
        exit_when_done: leave when the person is done (else keep publishing, robot idle).
        teach_node: name of the teach node whose services and topics the person uses.
        map_frame: frame of the pose and the map.
        realistic: odometry + AMCL + camera latency (True) or a pose with every frame.
        camera_rate_hz: camera frames (and simulation steps) per second.
        camera_latency_s: realistic: images are published this long after their stamp (s).
        activate: call the teach node's ``~/activate`` once it is up.
        device: what the simulated person guides with: the laser pointer, or marker cards
            (the frames then show the card, no spot; the sim logs the ``-p`` parameters the
            teach node then needs).
    """

    scenario: str = "carpet"
    seed: int = 0
    profile: str = "expert"
    start_index: int = 0
    speed: float = 1.0
    cmd_timeout_s: float = 0.5
    max_duration_s: float = 600.0
    exit_when_done: bool = False
    teach_node: str = "virtual_borders"
    map_frame: str = "map"
    realistic: bool = True
    camera_rate_hz: float = 15.0
    camera_latency_s: float = 0.04
    activate: bool = True
    device: DeviceKind = DeviceKind.POINTER

    def __post_init__(self) -> None:
        if not (0 < self.speed <= 20):
            raise ConfigError(f"speed must lie in (0, 20], got {self.speed}")
        if not (self.cmd_timeout_s > 0 and self.max_duration_s > 0):
            raise ConfigError("cmd_timeout_s and max_duration_s must be positive")
        if self.realistic and self.speed != 1.0:
            raise ConfigError("the realistic mode runs in real time: --speed needs --ideal")
        if not (0 < self.camera_rate_hz <= 60 and 0 <= self.camera_latency_s < 1):
            raise ConfigError("camera_rate_hz must lie in (0, 60], camera_latency_s in [0, 1)")
