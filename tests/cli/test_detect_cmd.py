"""``vborders detect`` end to end: output lines, JSON, depth, camera files and errors."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from virtual_borders.cli import main
from virtual_borders.detection import kinect_camera_info, save_camera_info


def spot_image(path: Path, centre: tuple[int, int] | None = (300, 200)) -> Path:
    """A grey floor with a white-core red spot at ``centre`` (or none)."""
    img: npt.NDArray[np.uint8] = np.full((480, 640, 3), 90, np.uint8)
    if centre is not None:
        cv2.circle(img, centre, 5, (40, 30, 250), -1)
        cv2.circle(img, centre, 2, (255, 255, 255), -1)
    cv2.imwrite(str(path), img)
    return path


def test_plain_output_one_line_per_image(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = spot_image(tmp_path / "a.png")
    b = spot_image(tmp_path / "b.png", None)
    assert main(["detect", str(a), str(b)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith(f"{a}: spot at u=300.00 v=200.00 V=255 area=")
    assert lines[1] == f"{b}: no spot"


def test_json_with_depth_gives_camera_frame_position(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    img = spot_image(tmp_path / "a.png", (420, 300))
    depth = tmp_path / "d.png"
    cv2.imwrite(str(depth), np.full((480, 640), 800, np.uint16))  # 11 px: 17 mm
    cam = tmp_path / "cam.yaml"
    save_camera_info(kinect_camera_info(), cam)
    assert (
        main(["detect", str(img), "--depth", str(depth), "--camera-info", str(cam), "--json"]) == 0
    )
    record = json.loads(capsys.readouterr().out)
    assert record["image"] == str(img) and record["found"] is True
    assert (record["u"], record["v"], record["value"]) == (420.0, 300.0, 255)
    assert record["area_px"] > 50
    assert record["z"] == pytest.approx(0.8)
    assert record["x"] == pytest.approx((420 - 319.5) / 525 * 0.8)
    assert record["y"] == pytest.approx((300 - 239.5) / 525 * 0.8)


def test_json_no_spot_and_no_depth_at_the_spot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = spot_image(tmp_path / "a.png")
    b = spot_image(tmp_path / "b.png", None)
    holes = tmp_path / "holes.npy"
    np.save(holes, np.full((480, 640), np.nan, np.float32))
    assert main(["detect", str(a), str(b), "--depth", str(holes), "--json"]) == 0
    first, second = (json.loads(line) for line in capsys.readouterr().out.splitlines())
    assert first["found"] and first["z"] is None and first["x"] is None
    assert second == {
        "image": str(b),
        "found": False,
        "u": None,
        "v": None,
        "value": None,
        "area_px": None,
        "circularity": None,
        "x": None,
        "y": None,
        "z": None,
    }
    assert main(["detect", str(a), "--depth", str(holes)]) == 0
    assert capsys.readouterr().out.rstrip().endswith("(no depth at the spot)")


@pytest.mark.parametrize(
    ("flags", "masks"),
    [(["--fast"], 4), ([], 5)],  # the verified default also shows its red path's mask
)
def test_debug_writes_the_stage_panel(tmp_path: Path, flags: list[str], masks: int) -> None:
    img = spot_image(tmp_path / "frame.png")
    out = tmp_path / "debug"
    assert main(["detect", str(img), "--debug", str(out), *flags]) == 0
    panel = cv2.imread(str(out / "frame_debug.png"))
    assert panel is not None
    # the frame and each mask, titled, with 4 px gaps; the accepted blob is the last mask
    assert panel.shape == (500, (masks + 1) * 640 + masks * 4, 3)
    assert panel[20 + 200, masks * (640 + 4) + 300].tolist() == [255, 255, 255]


def test_the_verified_default_and_fast_exclude_each_other(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    img = spot_image(tmp_path / "frame.png")
    with pytest.raises(SystemExit) as exit_info:
        main(["detect", str(img), "--fast", "--verified"])
    assert exit_info.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_green_colour_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    img = spot_image(tmp_path / "red.png")
    assert main(["detect", str(img), "--colour", "green"]) == 0
    assert capsys.readouterr().out.strip().endswith("no spot")


@pytest.mark.parametrize(
    ("make", "match"),
    [
        ("missing", "no such image"),
        ("garbage", "cannot read the image"),
        ("depth-size", "depth is 320x240"),
        ("depth-8bit", "uint16 millimetres"),
        ("depth-count", "once per image"),
        ("camera-size", "camera info is 320x240"),
        ("camera-bad", "image_width"),
    ],
)
def test_bad_input_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: str, match: str
) -> None:
    img = spot_image(tmp_path / "a.png")
    args = ["detect", str(img)]
    if make == "missing":
        args = ["detect", str(tmp_path / "nope.png")]
    elif make == "garbage":
        (tmp_path / "g.png").write_bytes(b"not a png")
        args = ["detect", str(tmp_path / "g.png")]
    elif make.startswith("depth"):
        depth = tmp_path / "d.png"
        arr = (
            np.zeros((240, 320), np.uint16)
            if make == "depth-size"
            else np.zeros((480, 640), np.uint8)
        )
        cv2.imwrite(str(depth), arr)
        args += ["--depth", str(depth)]
        if make == "depth-count":
            args = [
                "detect",
                str(img),
                str(img),
                str(img),
                "--depth",
                str(depth),
                "--depth",
                str(depth),
            ]
    elif make == "camera-size":
        save_camera_info(kinect_camera_info(320, 240), tmp_path / "c.yaml")
        args += ["--camera-info", str(tmp_path / "c.yaml")]
    else:
        (tmp_path / "c.yaml").write_text("image_width: x\n")
        args += ["--camera-info", str(tmp_path / "c.yaml")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and match in err[0]


def test_help_explains_the_output(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["detect", "--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for needed in ("--depth", "--camera-info", "--json", "--debug", "millimetres", "optical"):
        assert needed in text


def test_debug_names_two_images_of_the_same_file_name_apart(tmp_path: Path) -> None:
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    a = spot_image(tmp_path / "x" / "frame.png")
    b = spot_image(tmp_path / "y" / "frame.png", None)
    out = tmp_path / "debug"
    assert main(["detect", str(a), str(b), "--debug", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["frame_2_debug.png", "frame_debug.png"]
    first = cv2.imread(str(out / "frame_debug.png"))
    second = cv2.imread(str(out / "frame_2_debug.png"))
    assert first is not None and second is not None
    assert not np.array_equal(first, second)  # the spot image and the empty one


def test_pgm_claiming_a_huge_size_is_one_error_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "huge.pgm"
    path.write_bytes(b"P5\n100000 100000\n255\n" + bytes(100))
    assert main(["detect", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"error: {path}: cannot read the image")


def _dim_spot_frames(folder: Path, n: int) -> list[Path]:
    """Frames of a textured floor with a dim red spot (V 205) the default misses."""
    folder.mkdir()
    rng = np.random.default_rng(3)
    floor = rng.integers(70, 110, (240, 320, 3)).astype(np.uint8)
    paths = []
    for k in range(n):
        img = floor.copy()
        cv2.circle(
            img, (int(rng.integers(20, 300)), int(rng.integers(20, 220))), 2, (60, 60, 205), -1
        )
        paths.append(folder / f"f{k:02d}.png")
        cv2.imwrite(str(paths[-1]), img)
    return paths


def test_calibrate_writes_a_config_that_detect_loads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    paths = _dim_spot_frames(tmp_path / "frames", 24)
    out = tmp_path / "det.yaml"
    assert main(["detect", "calibrate", str(tmp_path / "frames"), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "spot found in 24 of 24 frames" in text
    assert "min_value: 215 ->" in text
    assert "recall 0.000 ->" in text
    assert out.is_file()
    assert main(["detect", str(paths[0]), "--fast"]) == 0  # calibrate fits the fast path
    assert capsys.readouterr().out.strip().endswith("no spot")
    assert main(["detect", str(paths[0]), "--config", str(out)]) == 0
    assert ": spot at u=" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["missing.png", "--out", "det.yaml"], "missing.png: no such image file"),
        (["flat", "--out", "det.yaml"], "no unambiguous laser spot"),
        (["mixed", "--out", "det.yaml"], "one size"),
        (["flat"], "needs --out"),
        (["bad.mp4", "--out", "det.yaml"], "cannot read it as an image or a video"),
    ],
)
def test_calibrate_bad_input_is_one_error_line(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    extra: list[str],
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "flat").mkdir()
    (tmp_path / "mixed").mkdir()
    for k in range(4):
        cv2.imwrite(str(tmp_path / "flat" / f"{k}.png"), np.full((60, 80, 3), 90, np.uint8))
        size = (60, 80, 3) if k % 2 else (50, 80, 3)
        cv2.imwrite(str(tmp_path / "mixed" / f"{k}.png"), np.full(size, 90, np.uint8))
    (tmp_path / "bad.mp4").write_bytes(b"not a video")
    assert main(["detect", "calibrate", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and message in err[0]


def test_a_phone_sized_photo_gives_the_spot_in_its_own_pixels(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A 4000 x 3000 photo (the spot ~40 times the pixels of a 640 x 480 frame, far above the
    area limit at that size) is searched at 640 px and the spot reported in the photo's
    pixels, within one 640-px pixel (6.25 photo px) of its centre."""
    img: npt.NDArray[np.uint8] = np.full((3000, 4000, 3), 90, np.uint8)
    cv2.circle(img, (2500, 1200), 31, (40, 30, 250), -1)
    cv2.circle(img, (2500, 1200), 12, (255, 255, 255), -1)
    path = tmp_path / "photo.jpg"
    cv2.imwrite(str(path), img)
    assert main(["detect", str(path), "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["found"] is True
    assert abs(record["u"] - 2500) <= 6.25 and abs(record["v"] - 1200) <= 6.25


def test_verified_finds_the_spot_and_nothing_on_a_bare_floor(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    a = spot_image(tmp_path / "a.png")
    b = spot_image(tmp_path / "b.png", None)
    assert main(["detect", "--verified", "--json", str(a), str(b)]) == 0
    first, second = (json.loads(line) for line in capsys.readouterr().out.splitlines())
    assert first["found"] is True
    assert abs(first["u"] - 300.0) <= 1.0 and abs(first["v"] - 200.0) <= 1.0
    assert second["found"] is False


@pytest.mark.parametrize(
    ("extra", "match"),
    [
        (["--verified", "--colour", "green"], "red pointer only"),
        (["--verified", "--config", "det.yaml"], "--verified and --config exclude"),
        (["--fast", "--config", "det.yaml"], "--fast and --config exclude"),
    ],
)
def test_verified_refuses_what_it_cannot_do(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], match: str
) -> None:
    img = spot_image(tmp_path / "a.png")
    assert main(["detect", str(img), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and match in err[0]
