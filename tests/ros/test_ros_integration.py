"""Both nodes as separate processes over real DDS: the simulated person teaches the carpet
with the sim publishing as a Nav2 robot does (odometry at 50 Hz with drift, ``amcl_pose`` only
after 0.25 m / 0.2 rad, camera latency).

``vborders ros teach`` and ``vborders ros sim --scenario carpet`` run as subprocesses in a
private ROS_DOMAIN_ID with localhost-only discovery, in real time, and the test watches the
graph from a third participant: the state goes start -> record -> keep_off -> start,
``virtual_borders/map`` and ``keepout_filter_mask`` then carry the carpet's keep-off area
(Jaccard >= 0.8 against the ground truth), the borders file holds the border, ``amcl_pose``
came at most twice a second, and no command came before the sim's operator activated the
node. Then, by the messages' stamps against this host's clock: a fault injected into a frame
callback gives a zero after that frame and silence while inactive; killing the sim gives one
zero after its last frame and odometry; SIGINT gives a last zero. (How soon each zero comes
depends on the machine's load: benchmarks/bench_watchdog.py measures it.)
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO

import numpy as np
import numpy.typing as npt
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.client import Client
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo as CameraInfoMsg
from std_msgs.msg import Bool, String
from std_srvs.srv import Trigger

from virtual_borders.borders import load_borders
from virtual_borders.evaluation.metrics import jaccard_index
from virtual_borders.evaluation.runs import ground_truth_mask
from virtual_borders.ros import conversions as conv
from virtual_borders.ros.qos import COMMAND_QOS, LATCHED_QOS, SENSOR_QOS
from virtual_borders.ros.teach_node import CMD_TOPIC, ODOM_QOS
from virtual_borders.sim.scenario import load_scenario

from .conftest import Graph

pytestmark = pytest.mark.ros

SCENARIO = "carpet"
TEACH_TIMEOUT_S = 150.0  # about 50 s on an idle 2-core machine; the sim slows down under load
STATES_QOS = QoSProfile(
    depth=20, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
VBORDERS = [
    sys.executable,
    "-c",
    "import sys; from virtual_borders.cli import main; sys.exit(main())",
]


class Watcher:
    """What a third participant sees of the graph (receipt times: this host's clock)."""

    def __init__(self, graph: Graph) -> None:
        node = graph.probe
        self.graph = graph
        self.states: list[str] = []
        self.posterior: list[OccupancyGridMsg] = []
        self.masks: list[OccupancyGridMsg] = []
        self.cmds: list[tuple[float, Twist]] = []
        self.cmds_before_active = 0  # commands received before the first active=True
        self.active: list[tuple[float, bool]] = []
        self.amcl: list[float] = []  # stamps
        self.odom_s = self.frame_s = 0.0  # newest stamps
        self.frames: list[tuple[float, float]] = []  # (received, stamp) of camera infos
        node.create_subscription(
            String, "virtual_borders/state", lambda m: self.states.append(m.data), STATES_QOS
        )
        node.create_subscription(
            OccupancyGridMsg, "virtual_borders/map", self.posterior.append, LATCHED_QOS
        )
        node.create_subscription(
            OccupancyGridMsg, "keepout_filter_mask", self.masks.append, LATCHED_QOS
        )
        node.create_subscription(Twist, CMD_TOPIC, self._cmd, COMMAND_QOS)
        node.create_subscription(
            Bool,
            "virtual_borders/active",
            lambda m: self.active.append((time.time(), m.data)),
            STATES_QOS,
        )
        node.create_subscription(
            PoseWithCovarianceStamped,
            "amcl_pose",
            lambda m: self.amcl.append(conv.stamp_to_s(m.header.stamp)),
            STATES_QOS,
        )
        node.create_subscription(Odometry, "odom", self._odom, ODOM_QOS)
        node.create_subscription(CameraInfoMsg, "camera/color/camera_info", self._info, SENSOR_QOS)

    def _cmd(self, msg: Twist) -> None:
        if not any(a for _, a in self.active):
            self.cmds_before_active += 1
        self.cmds.append((time.time(), msg))

    def _odom(self, msg: Odometry) -> None:
        self.odom_s = max(self.odom_s, conv.stamp_to_s(msg.header.stamp))

    def _info(self, msg: CameraInfoMsg) -> None:
        stamp = conv.stamp_to_s(msg.header.stamp)
        self.frame_s = max(self.frame_s, stamp)
        self.frames.append((time.time(), stamp))

    def newest_frame_before(self, t: float) -> float:
        """Stamp of the newest frame received before ``t`` (the node processes the newest
        frame it has, and frames reach it and this watcher at about the same time)."""
        return max(stamp for received, stamp in self.frames if received <= t)

    def taught(self) -> bool:
        cycle = _collapse(self.states)
        done = any(
            cycle[i : i + 4] == ["start", "record", "keep_off", "start"] for i in range(len(cycle))
        )
        return done and bool(self.masks) and bool(np.any(_cells(self.masks[-1]) == 100))

    def cmds_after(self, t: float) -> list[Twist]:
        return [c for s, c in self.cmds if s > t]

    def first_after(self, t: float) -> tuple[float, Twist] | None:
        return next(((s, c) for s, c in self.cmds if s > t), None)

    def call(self, service: str) -> Trigger.Response:
        return self.graph.call_trigger(f"virtual_borders/{service}")

    def inject_fault(self) -> None:
        """Set ``fault_at_frame`` to 1: the teach node raises in its next frame callback."""
        client: Client[SetParameters.Request, SetParameters.Response] = (
            self.graph.probe.create_client(SetParameters, "virtual_borders/set_parameters")
        )
        assert self.graph.spin_until(client.service_is_ready, 5.0)
        value = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=1)
        request = SetParameters.Request(parameters=[Parameter(name="fault_at_frame", value=value)])
        future = client.call_async(request)
        assert self.graph.spin_until(future.done, 5.0)
        result = future.result()
        assert result is not None and result.results[0].successful


def _is_zero(cmd: Twist) -> bool:
    return bool(cmd.linear.x == 0.0 and cmd.angular.z == 0.0)


def _collapse(states: list[str]) -> list[str]:
    out: list[str] = []
    for s in states:
        if not out or out[-1] != s:
            out.append(s)
    return out


def _cells(msg: OccupancyGridMsg) -> npt.NDArray[np.int8]:
    return conv.grid_from_msg(msg).cells


def _start(args: list[str], env: dict[str, str], log: IO[bytes]) -> subprocess.Popen[bytes]:
    return subprocess.Popen(VBORDERS + args, env=env, stdout=log, stderr=subprocess.STDOUT)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=10)


@pytest.fixture
def logs(tmp_path: Path) -> Iterator[dict[str, IO[bytes]]]:
    files: dict[str, IO[bytes]] = {n: (tmp_path / f"{n}.log").open("wb") for n in ("teach", "sim")}
    yield files
    for f in files.values():
        f.close()


def _tail(path: Path) -> str:
    return path.read_text(errors="replace")[-3000:] if path.exists() else ""


def _watchdog_stops(log: Path) -> int:
    """How often the teach node's watchdog stopped the robot for stale input (its log)."""
    text = log.read_text(errors="replace") if log.exists() else ""
    return sum(
        ("no frame for" in line or "odometry stopped" in line) and "stopping the robot" in line
        for line in text.splitlines()
    )


def _diagnosis(watcher: Watcher, tmp_path: Path) -> str:
    teach, sim = _tail(tmp_path / "teach.log"), _tail(tmp_path / "sim.log")
    return f"states {_collapse(watcher.states)}\n--- teach\n{teach}\n--- sim\n{sim}"


@pytest.mark.usefixtures("realtime_slot")
def test_teach_the_carpet_over_dds(
    graph: Graph, ros_env: dict[str, str], tmp_path: Path, logs: dict[str, IO[bytes]]
) -> None:
    env = {**os.environ, **ros_env, "PYTHONUNBUFFERED": "1", "PYTHONFAULTHANDLER": "1"}
    borders_file = tmp_path / "borders.geojson"
    watcher = Watcher(graph)
    teach = _start(["ros", "teach", "--borders-file", str(borders_file)], env, logs["teach"])
    sim = _start(["ros", "sim", "--scenario", SCENARIO], env, logs["sim"])
    try:
        ok = graph.spin_until(watcher.taught, TEACH_TIMEOUT_S)
        diagnosis = _diagnosis(watcher, tmp_path)
        assert ok, diagnosis
        graph.spin_for(0.5)  # the last map and mask of the commit
        _check_the_taught_carpet(watcher, borders_file, diagnosis)

        # AMCL as Nav2 runs it: the first (initial) pose, then only after motion, <= 2 Hz
        assert len(watcher.amcl) >= 5, diagnosis
        assert float(np.min(np.diff(watcher.amcl))) >= 0.5 - 1e-6
        # nothing on the velocity topic before the operator activated the node
        # (counted, not timed: the node publishes ``active`` before its first command, but two
        # topics may reach this participant in either order, so the first command may overtake
        # it; a node that drove while inactive would have sent one a frame)
        assert any(a for _, a in watcher.active), diagnosis
        assert watcher.cmds, diagnosis
        assert watcher.cmds_before_active <= 1, (watcher.cmds_before_active, diagnosis)

        # a fault in a frame callback: a zero after that frame, then silence
        asked = time.time()
        watcher.inject_fault()
        assert graph.spin_until(lambda: watcher.active[-1][1] is False, 3.0), diagnosis
        last = watcher.cmds[-1]
        assert _is_zero(last[1])
        assert last[0] > asked
        assert last[0] >= watcher.newest_frame_before(last[0]), diagnosis
        quiet_from = time.time()
        graph.spin_for(1.0)
        assert watcher.cmds_after(quiet_from) == [], "published while inactive"

        # frames and odometry stop (the sim is killed): one zero after both
        assert watcher.call("activate").success
        graph.spin_for(1.0)
        assert watcher.cmds_after(quiet_from), diagnosis
        log = tmp_path / "teach.log"
        stops_before = _watchdog_stops(log)  # a late frame while teaching also stops it
        sim.kill()
        killed_at = time.time()
        sim.wait(timeout=10)
        assert graph.spin_until(lambda: _watchdog_stops(log) > stops_before, 10.0), diagnosis
        graph.spin_for(1.0)  # the zero's delivery; then nothing more may come
        published = len(watcher.cmds)
        graph.spin_for(1.0)
        last_input = max(watcher.odom_s, watcher.frame_s)
        assert last_input < killed_at
        assert _watchdog_stops(log) == stops_before + 1, diagnosis  # one stop: one zero
        assert len(watcher.cmds) == published, "published after the watchdog's zero"
        last_t, last_cmd = watcher.cmds[-1]
        assert _is_zero(last_cmd)
        assert last_t > last_input  # it follows every input

        _sigint_leaves_a_zero(graph, watcher, teach)
    finally:
        _stop(sim)
        _stop(teach)


def _sigint_leaves_a_zero(graph: Graph, watcher: Watcher, teach: subprocess.Popen[bytes]) -> None:
    """SIGINT stops the teach node cleanly (exit 0), its last command a zero velocity."""
    stopped_at = time.time()
    teach.send_signal(signal.SIGINT)
    assert graph.spin_until(lambda: bool(watcher.cmds_after(stopped_at)), 5.0)
    assert teach.wait(timeout=10) == 0
    assert _is_zero(watcher.cmds_after(stopped_at)[-1])


def _check_the_taught_carpet(watcher: Watcher, borders_file: Path, diagnosis: str) -> None:
    scenario = load_scenario(SCENARIO)
    truth = ground_truth_mask(scenario)
    mask = _cells(watcher.masks[-1])
    assert set(np.unique(mask).tolist()) <= {0, 100}
    assert jaccard_index(mask == 100, truth) >= 0.8, diagnosis
    posterior = conv.grid_from_msg(watcher.posterior[-1])
    assert posterior.same_geometry(scenario.prior)
    added = posterior.obstacle_mask() & ~scenario.prior.obstacle_mask()
    assert jaccard_index(added, truth & ~scenario.prior.obstacle_mask()) >= 0.8
    assert len(load_borders(borders_file)) == 1
