"""Map loading within stated limits: an image above MapLimits.max_cells is refused from its
header, a map is read without float64 copies, Pillow's warnings are one log line."""

from __future__ import annotations

import logging
import struct
import tracemalloc
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from virtual_borders.cli import main
from virtual_borders.errors import MapError, MapLoadError
from virtual_borders.maps import OccupancyGrid, Pixels, cells_from_pixels, load_map, save_map
from virtual_borders.maps.io import DEFAULT_LIMITS, MapLimits, read_pixels


def _chunk(kind: bytes, data: bytes) -> bytes:
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))


def _huge_png(path: Path, width: int, height: int) -> None:
    """A PNG whose header claims width x height grey pixels (its data is one empty row)."""
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    data = zlib.compress(b"\x00" * (width + 1))
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + _chunk(b"IHDR", header)
        + _chunk(b"IDAT", data)
        + _chunk(b"IEND", b"")
    )


def _yaml_for(folder: Path, image: str) -> Path:
    path = folder / "map.yaml"
    path.write_text(
        f"image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    return path


def test_a_13000_by_13000_image_is_refused_before_decoding(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _huge_png(tmp_path / "huge.png", 13_000, 13_000)
    assert (tmp_path / "huge.png").stat().st_size < 20_000
    yaml_path = _yaml_for(tmp_path, "huge.png")
    tracemalloc.start()
    try:
        assert main(["map", "info", str(yaml_path)]) == 2
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert "13000 x 13000 = 169,000,000 cells is more than the limit of 64,000,000 cells" in err
    assert "MapLimits.max_cells" in err
    assert peak < 5_000_000  # bytes: nothing of the image's size was allocated


def test_the_limit_is_inclusive_and_configurable(tmp_path: Path) -> None:
    Image.new("L", (40, 25), 254).save(tmp_path / "m.png")
    assert read_pixels(tmp_path / "m.png", limits=MapLimits(max_cells=1000)).shape == (25, 40)
    with pytest.raises(MapLoadError, match="40 x 25 = 1,000 cells is more than the limit of 999"):
        read_pixels(tmp_path / "m.png", limits=MapLimits(max_cells=999))
    with pytest.raises(MapError, match="max_cells must be a whole number >= 1"):
        MapLimits(max_cells=0)
    assert DEFAULT_LIMITS.max_cells == 64_000_000


def test_loading_allocates_no_float64_copy_of_the_image(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    cells = rng.choice(np.array([-1, 0, 100], np.int8), size=(1000, 1200))
    save_map(OccupancyGrid(cells, 0.05), tmp_path / "big.yaml")
    tracemalloc.start()
    try:
        grid = load_map(tmp_path / "big.yaml")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(grid.cells, cells)
    # 1.2 M cells: the decoded image (1 B), uint16 sums (2 B), the int8 grid and its flip
    # (1 B each); one float64 copy alone would be 8 B a cell.
    assert peak < 6 * cells.size


def test_pixels_hold_integers_and_refuse_fractions() -> None:
    pixels = Pixels.from_grey(np.array([[0, 254, 128]], np.uint8))
    assert pixels.rgb_sum.dtype == np.uint16
    assert cells_from_pixels(pixels).tolist() == [[100, 0, -1]]
    wide = Pixels.from_grey(np.array([[0, 65535]], np.uint16), max_value=65535.0)
    assert wide.rgb_sum.dtype == np.uint32 and wide.rgb_sum.tolist() == [[0, 196605]]
    with pytest.raises(MapError, match="whole numbers"):
        Pixels.from_grey(np.array([[0.5]]))
    with pytest.raises(MapError, match=r"grey samples must lie in 0..255"):
        Pixels.from_grey(np.array([[300]]))


def test_pillow_warnings_become_one_log_line(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "m.png"
    Image.new("L", (8, 8), 254).save(path)
    limit = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = 40  # Pillow warns (DecompressionBombWarning) above this
    try:
        with caplog.at_level(logging.WARNING, logger="virtual_borders.maps.io"):
            pixels = read_pixels(path)
    finally:
        Image.MAX_IMAGE_PIXELS = limit
    assert pixels.shape == (8, 8)
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 1 and "\n" not in messages[0]
    assert messages[0].startswith(f"{path}: Image size (64 pixels) exceeds limit")
    assert capsys.readouterr().err == ""
