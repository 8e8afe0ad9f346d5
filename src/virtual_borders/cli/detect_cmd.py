"""``vborders detect``: find the laser spot in images; with depth, also its 3-D position."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, NotRequired, TypedDict

import cv2
import numpy as np
import numpy.typing as npt

from virtual_borders.detection import (
    COLOUR_HUES,
    CameraInfo,
    DetectorConfig,
    SpotDetection,
    debug_panel,
    kinect_camera_info,
    load_camera_info,
    spot_depth_m,
)
from virtual_borders.detection.debug import write_png
from virtual_borders.detection.depth import pixel_to_optical
from virtual_borders.errors import ConfigError, DetectionError

if TYPE_CHECKING:
    from virtual_borders.detection.detector import LaserSpotDetector

__all__ = ["register", "run_detect"]

_EPILOG = """\
output: one line per image, "IMAGE: spot at u=.. v=.. V=.. area=.. px" or "IMAGE: no spot";
with --json one JSON object per line with image, found, u, v, value, area_px, circularity and,
when depth is given, x, y, z in metres in the camera's optical frame (z forward, x right,
y down; null when the depth image has no valid depth around the spot).

depth: a 16-bit PNG (millimetres), a float32 TIFF (metres) or a .npy array (uint16 mm or
float32 m), registered to the colour image and of the same size. Give --depth once for all
images or once per image. Without --camera-info a Kinect-like camera (fx = fy = 525 px at
640 x 480, scaled to the image) is assumed.

calibration: vborders detect calibrate FRAMES... --out det.yaml [--negatives FRAMES...]
FRAMES are images, folders of images or short videos, with the pointer's spot on the floor
(moving between frames helps: the spot is found as what differs from the median frame);
--negatives are frames of the same camera and floor without it. The thresholds are fitted to
the frames (a quarter of them held back), the changes and the precision / recall on the
held-back frames before and after are printed, and det.yaml is written; load it with
`vborders detect --config det.yaml`, `vborders demo --detector-config det.yaml` or the ROS
node (vborders ros teach -p detector_config:=det.yaml).
"""


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``detect`` to ``subparsers``."""
    parser = subparsers.add_parser(
        "detect",
        help="find the laser spot in images (and its 3-D position with depth)",
        description=(
            "Run the laser-spot pipeline of Sprute et al. (IRC 2019) on colour images: red "
            "mask AND locally bright mask, blobs, size and circularity filters, the V "
            "threshold, the brightest survivor wins; with depth also the metric size filter "
            "and the spot's position in the camera frame. For a red pointer the candidates "
            "then go to the shipped learned verifier (--verified, the default; --fast skips it)."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("images", nargs="+", metavar="IMAGE", type=Path, help="colour images")
    parser.add_argument(
        "--depth",
        action="append",
        type=Path,
        metavar="D",
        help="registered depth image (once for all images or once per image)",
    )
    parser.add_argument(
        "--camera-info", type=Path, metavar="CAM.yaml", help="ROS CameraInfo YAML intrinsics"
    )
    parser.add_argument(
        "--colour",
        default="red",
        choices=sorted(COLOUR_HUES),
        help="pointer colour (default: red)",
    )
    parser.add_argument("--json", action="store_true", help="one JSON object per line")
    parser.add_argument(
        "--debug",
        type=Path,
        metavar="DIR",
        help="write DIR/<image>_debug.png: the frame and each stage's mask side by side",
    )
    parser.add_argument(
        "--config", type=Path, metavar="DET.yaml", help="detector config (from calibrate)"
    )
    path = parser.add_mutually_exclusive_group()
    path.add_argument(
        "--verified",
        action="store_true",
        help=(
            "red pointer: propose more candidates and let the shipped learned verifier pick "
            "(DetectorConfig.verified()); the default for a red pointer without --config: far "
            "fewer false spots on floors and cameras the fast path was not tuned on, about 0.05 s "
            "a frame (see the README's detection figures)"
        ),
    )
    path.add_argument(
        "--fast",
        action="store_true",
        help=(
            "the fast path alone (the paper's pipeline, hundreds of frames/s; what the teaching "
            "loop runs by default), without the learned verifier"
        ),
    )
    parser.add_argument(
        "--out", type=Path, metavar="DET.yaml", help="calibrate: the config file to write"
    )
    parser.add_argument(
        "--negatives",
        nargs="+",
        type=Path,
        default=[],
        metavar="FRAMES",
        help="calibrate: frames of the same camera and floor without the spot",
    )
    parser.set_defaults(handler=run_detect)


def read_colour(path: Path) -> npt.NDArray[np.uint8]:
    """A BGR uint8 image from ``path``; DetectionError when it cannot be read."""
    if not path.is_file():
        raise DetectionError(f"{path}: no such image file")
    try:
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    except cv2.error as exc:  # e.g. a header claiming more pixels than OpenCV accepts
        reason = str(exc).strip().splitlines()[-1] if str(exc).strip() else "OpenCV refused it"
        raise DetectionError(f"{path}: cannot read the image ({reason})") from None
    if image is None:
        raise DetectionError(f"{path}: cannot read the image (not a supported image file)")
    out: npt.NDArray[np.uint8] = np.ascontiguousarray(image, dtype=np.uint8)
    return out


def read_depth(path: Path) -> npt.NDArray[np.uint16] | npt.NDArray[np.float32]:
    """A depth image: uint16 millimetres or float32 metres; DetectionError otherwise."""
    if not path.is_file():
        raise DetectionError(f"{path}: no such depth file")
    if path.suffix.lower() == ".npy":
        try:
            depth = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise DetectionError(f"{path}: cannot read the depth array: {exc}") from None
    else:
        try:
            depth = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        except cv2.error:
            depth = None
        if depth is None:
            raise DetectionError(f"{path}: cannot read the depth image")
    if depth.ndim != 2 or depth.dtype not in (np.uint16, np.float32):
        raise DetectionError(
            f"{path}: depth must be one channel of uint16 millimetres or float32 metres, "
            f"got {depth.dtype} with shape {depth.shape}"
        )
    result: npt.NDArray[np.uint16] | npt.NDArray[np.float32] = depth
    return result


def _depth_paths(args: argparse.Namespace) -> list[Path | None]:
    depths: list[Path] = args.depth or []
    if not depths:
        return [None] * len(args.images)
    if len(depths) == 1:
        return [depths[0]] * len(args.images)
    if len(depths) != len(args.images):
        raise DetectionError(
            f"give --depth once or once per image: {len(depths)} depths for "
            f"{len(args.images)} images"
        )
    return list(depths)


def _camera_for(image: npt.NDArray[np.uint8], given: CameraInfo | None, path: Path) -> CameraInfo:
    h, w = image.shape[:2]
    if given is None:
        return kinect_camera_info(w, h)
    if (given.width, given.height) != (w, h):
        raise DetectionError(
            f"{path}: the image is {w}x{h} but the camera info is {given.width}x{given.height}"
        )
    return given


class _Record(TypedDict):
    """One image's line of ``detect --json`` (pixels; x, y, z optical-frame metres)."""

    image: str
    found: bool
    u: float | None
    v: float | None
    value: int | None
    area_px: float | None
    circularity: float | None
    x: NotRequired[float | None]
    y: NotRequired[float | None]
    z: NotRequired[float | None]


def _record(
    path: Path,
    det: SpotDetection | None,
    depth: npt.NDArray[np.generic[object]] | None,
    info: CameraInfo,
) -> _Record:
    record: _Record = {
        "image": str(path),
        "found": det is not None,
        "u": None if det is None else det.u,
        "v": None if det is None else det.v,
        "value": None if det is None else det.value,
        "area_px": None if det is None else det.area_px,
        "circularity": None if det is None else det.circularity,
    }
    if depth is not None:
        xyz: list[float | None] = [None, None, None]
        if det is not None:
            z = spot_depth_m(depth, det.u, det.v)
            if z is not None:
                xyz = [float(c) for c in pixel_to_optical(det.u, det.v, z, info)]
        record["x"], record["y"], record["z"] = xyz
    return record


def _line(record: _Record) -> str:
    if not record["found"]:
        return f"{record['image']}: no spot"
    text = (
        f"{record['image']}: spot at u={record['u']:.2f} v={record['v']:.2f} "
        f"V={record['value']} area={record['area_px']:.0f} px"
    )
    if "z" in record:
        if record["z"] is None:
            text += " (no depth at the spot)"
        else:
            text += f" x={record['x']:.3f} y={record['y']:.3f} z={record['z']:.3f} m"
    return text


def run_detect(args: argparse.Namespace) -> int:
    """Handler of ``vborders detect`` (and of ``vborders detect calibrate``)."""
    if args.images and str(args.images[0]) == "calibrate" and not args.images[0].exists():
        return run_calibrate(args)
    if args.out is not None or args.negatives:
        raise DetectionError("--out and --negatives belong to 'vborders detect calibrate'")
    given = load_camera_info(args.camera_info) if args.camera_info else None
    depth_paths = _depth_paths(args)
    detector = _detector(args)
    debug_names = _debug_names(args.images)
    for path, depth_path, debug_name in zip(args.images, depth_paths, debug_names, strict=True):
        image = read_colour(path)
        info = _camera_for(image, given, path)
        depth = read_depth(depth_path) if depth_path is not None else None
        if depth is not None and depth.shape != image.shape[:2]:
            raise DetectionError(
                f"{depth_path}: depth is {depth.shape[1]}x{depth.shape[0]} but {path} is "
                f"{image.shape[1]}x{image.shape[0]}"
            )
        det = detector.detect(image, depth, info if depth is not None else None)
        record = _record(path, det, depth, info)
        print(json.dumps(_clean(record)) if args.json else _line(record), flush=True)
        if args.debug is not None:
            masks = detector.debug_masks(image, depth, info if depth is not None else None)
            write_png(args.debug / debug_name, debug_panel(image, masks, det))
    return 0


def _detector(args: argparse.Namespace) -> LaserSpotDetector:
    from virtual_borders.detection.detector import LaserSpotDetector
    from virtual_borders.warmup import ensure_warm

    ensure_warm()  # a first compile of the kernels is announced, not a silent pause
    if args.config is not None and (args.verified or args.fast):
        flag = "--verified" if args.verified else "--fast"
        raise ConfigError(f"{flag} and --config exclude each other (a config says it)")
    if args.verified and args.colour != "red":
        raise ConfigError("--verified: the verifier is trained for a red pointer only")
    if args.config is None:
        # Photos from cameras and floors nobody tuned on: the verified path is far more
        # precise there (README, held-back table), so it is the default for a red pointer.
        if args.colour == "red" and not args.fast:
            return LaserSpotDetector(DetectorConfig.verified())
        return LaserSpotDetector(DetectorConfig.for_colour(args.colour))
    from virtual_borders.detection.config_io import load_detector_config

    config, verifier = load_detector_config(args.config)
    return LaserSpotDetector(config, verifier)


_IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".pgm", ".ppm", ".pnm", ".tif", ".tiff"}
MAX_VIDEO_FRAMES = 2000


def read_frames(paths: list[Path]) -> list[npt.NDArray[np.uint8]]:
    """The colour frames of ``paths``: images, folders of images (sorted by name) or videos."""
    frames: list[npt.NDArray[np.uint8]] = []
    for path in paths:
        if path.is_dir():
            inside = sorted(p for p in path.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES)
            if not inside:
                raise DetectionError(f"{path}: no image files in this folder")
            frames += [read_colour(p) for p in inside]
        elif path.is_file() and path.suffix.lower() not in _IMAGE_SUFFIXES:
            frames += _video_frames(path)
        else:
            frames.append(read_colour(path))
    return frames


def _video_frames(path: Path) -> list[npt.NDArray[np.uint8]]:
    capture = cv2.VideoCapture(str(path))
    try:
        frames: list[npt.NDArray[np.uint8]] = []
        while capture.isOpened() and len(frames) < MAX_VIDEO_FRAMES:
            ok, frame = capture.read()
            if not ok or frame is None:
                break
            frames.append(np.ascontiguousarray(frame, dtype=np.uint8))
    finally:
        capture.release()
    if not frames:
        raise DetectionError(f"{path}: cannot read it as an image or a video")
    return frames


def run_calibrate(args: argparse.Namespace) -> int:
    """``vborders detect calibrate FRAMES... --out det.yaml [--negatives FRAMES...]``."""
    from virtual_borders.detection.calibrate import calibrate
    from virtual_borders.detection.config_io import save_detector_config

    if args.out is None:
        raise DetectionError("detect calibrate needs --out DET.yaml")
    if len(args.images) < 2:
        raise DetectionError("detect calibrate needs frames: images, folders or videos")
    positives = read_frames(list(args.images[1:]))
    negatives = read_frames(list(args.negatives)) if args.negatives else []
    base = DetectorConfig.for_colour(args.colour)
    result = calibrate(positives, negatives, base)
    save_detector_config(args.out, result.config)
    found, given = result.labelled
    print(f"spot found in {found} of {given} frames; {len(negatives)} negatives")
    for name, (old, new) in result.changes.items():
        print(f"  {name}: {old} -> {new}")
    if not result.changes:
        print("  no threshold changed (the defaults fit these frames best)")
    pos, neg = result.held_back
    (p0, r0), (p1, r1) = result.before, result.after
    print(
        f"held back {pos} frames with the spot and {neg} without: precision {p0:.3f} -> "
        f"{p1:.3f}, recall {r0:.3f} -> {r1:.3f}"
    )
    print(f"wrote {args.out}")
    return 0


def _debug_names(paths: list[Path]) -> list[str]:
    """``<stem>_debug.png`` per image; images whose stems collide (the same file name in two
    folders, or a.png and a.jpg) get ``<stem>_2_debug.png``, ``<stem>_3_debug.png``... in
    the order given, so that no debug picture overwrites another."""
    names: list[str] = []
    taken: set[str] = set()
    for path in paths:
        name, k = f"{path.stem}_debug.png", 1
        while name in taken:
            k += 1
            name = f"{path.stem}_{k}_debug.png"
        taken.add(name)
        names.append(name)
    return names


def _clean(record: _Record) -> dict[str, object]:
    """JSON-safe: NaN and inf become null."""
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in record.items()
    }
