"""The noise-free scene: each pixel's class, optical depth and colour (floor texture, wall
shade, background)."""

from __future__ import annotations

import numpy as np

from virtual_borders.sim.render.kernels.common import (
    F32,
    FLOOR,
    I32,
    NOTHING,
    U8,
    U32,
    U64,
    WALL,
    compiled,
    rint_u8,
)

__all__ = ["first_floor_row", "scene_pass"]


@compiled
def _row_gather(
    brow: I32, wall_dist: F32, wall_shade: F32, wdr: F32, shr: F32
) -> None:  # pragma: no cover - compiled
    """One row: the wall distance and face shade of each pixel's azimuth bin."""
    for u in range(brow.shape[0]):
        b = brow[u]
        wdr[u] = wall_dist[b]
        shr[u] = wall_shade[b]


@compiled
def _row_z(
    wdr: F32,
    fdist: F32,
    srow: F32,
    ihor: F32,
    fdepth: F32,
    cam_z: np.float32,
    wall_h: np.float32,
    zrow: F32,
) -> None:  # pragma: no cover - compiled
    """One row: the optical depth (m) of the wall or the floor."""
    for u in range(wdr.shape[0]):
        wd = wdr[u]
        wall = (wd < fdist[u]) & (cam_z + wd * srow[u] <= wall_h)
        zrow[u] = wd * ihor[u] if wall else fdepth[u]


@compiled
def _row_class(
    wdr: F32, fdist: F32, srow: F32, cam_z: np.float32, wall_h: np.float32, sel: I32
) -> tuple[int, int]:  # pragma: no cover - compiled
    """One row: each pixel's class; the span (first, last + 1) of its floor pixels (first
    >= last + 1: none)."""
    w = wdr.shape[0]
    first, end = w, 0
    for u in range(w):
        wd = wdr[u]
        front = wd < fdist[u]
        wall = front & (cam_z + wd * srow[u] <= wall_h)
        s = np.int32(WALL) if wall else np.int32(NOTHING)
        s = s if front else np.int32(FLOOR)
        sel[u] = s
        floor = s == FLOOR
        first = min(first, u if floor else w)
        end = max(end, u + 1 if floor else 0)
    return first, end


@compiled
def _row_level(
    wdr: F32, shr: F32, srow: F32, consts: F32, level: F32
) -> None:  # pragma: no cover - compiled
    """One row: the wall's brightness (the reference's ``_shade_walls`` before the gains)."""
    cam_z, coef, bright, low_h, low_level = consts[0], consts[2], consts[3], consts[4], consts[5]
    for u in range(wdr.shape[0]):
        height = cam_z + wdr[u] * srow[u]
        lv = shr[u] * (bright + coef * height)
        level[u] = low_level if height < low_h else lv


@compiled
def _row_flags(sel: I32, frow: U8) -> None:  # pragma: no cover - compiled
    for u in range(sel.shape[0]):
        frow[u] = np.uint8(sel[u])


@compiled
def _row_classify(
    brow: I32,
    fdist: F32,
    fdepth: F32,
    ihor: F32,
    srow: F32,
    wall_dist: F32,
    wall_shade: F32,
    consts: F32,
    level: F32,
    sel: I32,
    zrow: F32,
    frow: U8,
    wdr: F32,
    shr: F32,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """One row: each pixel's class (``sel`` and ``frow``), optical depth and wall level; the
    span of its floor pixels (``_row_class``). Separate loops, each over few arrays: a loop
    writing several arrays needs more run-time overlap checks than LLVM makes, and would not
    vectorise."""
    cam_z, wall_h = consts[0], consts[1]
    _row_gather(brow, wall_dist, wall_shade, wdr, shr)
    _row_z(wdr, fdist, srow, ihor, fdepth, cam_z, wall_h, zrow)
    span = _row_class(wdr, fdist, srow, cam_z, wall_h, sel)
    _row_level(wdr, shr, srow, consts, level)
    _row_flags(sel, frow)
    return span


@compiled
def _row_coords(
    xrow: F32, yrow: F32, affine: F32, twp: int, thp: int, ax: F32, cy: F32, index: I32
) -> None:  # pragma: no cover - compiled
    """One row: texture coordinates (``cv2.transform``: ``fma(m0, x, m1 y) + m2``, float32),
    the bilinear fractions and the index of the top-left tap in the padded texture (clamped
    into its 2-texel border, which holds the border colour)."""
    m0, m1, m2, m3, m4, m5 = affine[0], affine[1], affine[2], affine[3], affine[4], affine[5]
    lo = np.float32(-2.0)
    hi_x, hi_y = np.float32(twp - 4), np.float32(thp - 4)
    for u in range(xrow.shape[0]):
        x = xrow[u]
        y = yrow[u]
        tx = np.float32(np.float64(m0) * np.float64(x) + np.float64(m1 * y)) + m2
        ty = np.float32(np.float64(m3) * np.float64(x) + np.float64(m4 * y)) + m5
        fx0 = np.floor(tx)
        fy0 = np.floor(ty)
        ax[u] = tx - fx0
        cy[u] = ty - fy0
        fx0 = fx0 if fx0 > lo else lo
        fx0 = fx0 if fx0 < hi_x else hi_x
        fy0 = fy0 if fy0 > lo else lo
        fy0 = fy0 if fy0 < hi_y else hi_y
        index[u] = (np.int32(fy0) + 2) * twp + np.int32(fx0) + 2


@compiled
def _row_coords_x(
    x: np.float32, yrow: F32, affine: F32, twp: int, thp: int, ax: F32, cy: F32, index: I32
) -> None:  # pragma: no cover - compiled
    """``_row_coords`` of a row whose floor points share one ``x`` (a camera without roll:
    the floor row is at one distance ahead): the products with ``x`` are made once, the
    same float64 products, so the coordinates are the same to the bit."""
    m1, m2, m4, m5 = affine[1], affine[2], affine[4], affine[5]
    mx = np.float64(affine[0]) * np.float64(x)
    my = np.float64(affine[3]) * np.float64(x)
    lo = np.float32(-2.0)
    hi_x, hi_y = np.float32(twp - 4), np.float32(thp - 4)
    for u in range(yrow.shape[0]):
        y = yrow[u]
        tx = np.float32(mx + np.float64(m1 * y)) + m2
        ty = np.float32(my + np.float64(m4 * y)) + m5
        fx0 = np.floor(tx)
        fy0 = np.floor(ty)
        ax[u] = tx - fx0
        cy[u] = ty - fy0
        fx0 = fx0 if fx0 > lo else lo
        fx0 = fx0 if fx0 < hi_x else hi_x
        fy0 = fy0 if fy0 > lo else lo
        fy0 = fy0 if fy0 < hi_y else hi_y
        index[u] = (np.int32(fy0) + 2) * twp + np.int32(fx0) + 2


@compiled
def _coords(
    xrow: F32,
    yrow: F32,
    row_x: bool,
    affine: F32,
    twp: int,
    thp: int,
    ax: F32,
    cy: F32,
    index: I32,
) -> None:  # pragma: no cover - compiled
    """``_row_coords``, or ``_row_coords_x`` when ``row_x`` (every x of the row the same)."""
    if row_x:
        _row_coords_x(xrow[0], yrow, affine, twp, thp, ax, cy, index)
    else:
        _row_coords(xrow, yrow, affine, twp, thp, ax, cy, index)


@compiled
def _row_fetch(
    pairs: U64, twp: int, index: I32, q00: U32, q01: U32, q10: U32, q11: U32
) -> None:  # pragma: no cover - compiled
    """One row: the four taps of each pixel, two loads of texel pairs."""
    for u in range(index.shape[0]):
        i = index[u]
        t0 = pairs[i]
        t1 = pairs[i + twp]
        q00[u] = np.uint32(t0 & 0xFFFFFFFF)
        q01[u] = np.uint32(t0 >> 32)
        q10[u] = np.uint32(t1 & 0xFFFFFFFF)
        q11[u] = np.uint32(t1 >> 32)


@compiled
def _row_colours(
    consts: F32,
    ax: F32,
    cy: F32,
    sel: I32,
    level: F32,
    q00: U32,
    q01: U32,
    q10: U32,
    q11: U32,
    orow: U8,
) -> None:  # pragma: no cover - compiled
    """One row, its three channels interleaved into ``orow``: the floor's bilinear sample
    (``cv2.remap``'s float formula), the wall's shade or the background, selected by class."""
    for u in range(ax.shape[0]):
        a = ax[u]
        c = cy[u]
        s = sel[u]
        lv = level[u]
        t00, t01, t10, t11 = q00[u], q01[u], q10[u], q11[u]
        for ch in range(3):
            shift = np.uint32(8 * ch)
            p00 = np.float32(np.int32((t00 >> shift) & 255))
            p01 = np.float32(np.int32((t01 >> shift) & 255))
            p10 = np.float32(np.int32((t10 >> shift) & 255))
            p11 = np.float32(np.int32((t11 >> shift) & 255))
            top = p00 + a * (p01 - p00)
            bot = p10 + a * (p11 - p10)
            floor = rint_u8(top + c * (bot - top))
            shade = rint_u8(consts[6 + ch] * lv)
            out = shade if s == WALL else consts[9 + ch]
            out = out if s != FLOOR else floor
            orow[3 * u + ch] = np.uint8(out)


@compiled
def _row_floor_colours(
    ax: F32, cy: F32, q00: U32, q01: U32, q10: U32, q11: U32, orow: U8
) -> None:  # pragma: no cover - compiled
    """``_row_colours`` of a row that is all floor: the bilinear samples only."""
    for u in range(ax.shape[0]):
        a = ax[u]
        c = cy[u]
        t00, t01, t10, t11 = q00[u], q01[u], q10[u], q11[u]
        for ch in range(3):
            shift = np.uint32(8 * ch)
            p00 = np.float32(np.int32((t00 >> shift) & 255))
            p01 = np.float32(np.int32((t01 >> shift) & 255))
            p10 = np.float32(np.int32((t10 >> shift) & 255))
            p11 = np.float32(np.int32((t11 >> shift) & 255))
            top = p00 + a * (p01 - p00)
            bot = p10 + a * (p11 - p10)
            orow[3 * u + ch] = np.uint8(rint_u8(top + c * (bot - top)))


@compiled
def first_floor_row(
    bins: I32, floor_dist: F32, wall_dist: F32, start: int
) -> int:  # pragma: no cover - compiled
    """The first row from ``start`` on with a floor pixel (no wall of its bin nearer than its
    floor point, ``scene_pass``'s test), or the number of rows: the rows the warped floor
    can skip. Stops at that row's first floor pixel."""
    h, w = bins.shape
    for v in range(start, h):
        for u in range(w):
            if wall_dist[bins[v, u]] >= floor_dist[v, u]:
                return v
    return int(h)


@compiled
def _row_floor_only(fdepth: F32, zrow: F32, frow: U8) -> None:  # pragma: no cover - compiled
    """One all-floor row whose colours are in place (warped): its depth and classes."""
    for u in range(fdepth.shape[0]):
        zrow[u] = fdepth[u]
        frow[u] = np.uint8(FLOOR)


@compiled
def _row_warped(
    brow: I32,
    fdist: F32,
    fdepth: F32,
    ihor: F32,
    srow: F32,
    wall_dist: F32,
    wall_shade: F32,
    consts: F32,
    zrow: F32,
    frow: U8,
    orow: U8,
) -> None:  # pragma: no cover - compiled
    """One row whose floor colours are in ``orow`` already (warped): each pixel's class and
    depth, and the wall's shade or the background over the pixels that are not floor; the
    arithmetic of ``_row_classify`` and ``_row_colours`` (the same float32 expressions), in
    one scalar pass that leaves the floor pixels' colours alone."""
    cam_z, wall_h, coef, bright = consts[0], consts[1], consts[2], consts[3]
    low_h, low_level = consts[4], consts[5]
    for u in range(brow.shape[0]):
        b = brow[u]
        wd = wall_dist[b]
        if not wd < fdist[u]:  # no wall in front: floor
            zrow[u] = fdepth[u]
            frow[u] = np.uint8(FLOOR)
            continue
        height = cam_z + wd * srow[u]
        if height <= wall_h:
            zrow[u] = wd * ihor[u]
            frow[u] = np.uint8(WALL)
            lv = wall_shade[b] * (bright + coef * height)
            lv = low_level if height < low_h else lv
            for ch in range(3):
                orow[3 * u + ch] = np.uint8(rint_u8(consts[6 + ch] * lv))
        else:
            zrow[u] = fdepth[u]
            frow[u] = np.uint8(NOTHING)
            for ch in range(3):
                orow[3 * u + ch] = np.uint8(consts[9 + ch])


@compiled
def _min_table(wall_dist: F32) -> F32:  # pragma: no cover - compiled
    """A sparse table of ``wall_dist``'s minima: row ``k`` holds the least of the ``2**k``
    bins from each one on (fewer at the end), so that :func:`_range_min` answers any range
    with two look-ups. A minimum is one of its values whatever the order it is taken in (the
    distances are never NaN; +0 and -0 compare equal), so the answer is the scan's."""
    n = wall_dist.shape[0]
    levels = 1
    while (1 << levels) <= n:
        levels += 1
    table = np.empty((levels, n), np.float32)
    table[0] = wall_dist
    for k in range(1, levels):
        half = 1 << (k - 1)
        prev = table[k - 1]
        cur = table[k]
        for i in range(n - half):
            a = prev[i]
            b = prev[i + half]
            cur[i] = a if a < b else b
        for i in range(n - half, n):
            cur[i] = prev[i]
    return table


@compiled
def _range_min(table: F32, lo: int, hi: int) -> np.float32:  # pragma: no cover - compiled
    """The least wall distance of bins ``lo..hi`` (inclusive) from :func:`_min_table`."""
    k = 0
    while (2 << k) <= hi - lo + 1:
        k += 1
    a = np.float32(table[k, lo])
    b = np.float32(table[k, hi - (1 << k) + 1])
    return a if a < b else b


@compiled
def scene_pass(
    bins: I32,
    floor_x: F32,
    floor_y: F32,
    floor_dist: F32,
    floor_depth: F32,
    inv_horiz: F32,
    slope: F32,
    wall_dist: F32,
    wall_shade: F32,
    pairs: U64,
    pairs_width: int,
    affine: F32,
    consts: F32,
    row_reach: F32,
    row_bins: I32,
    row_x: bool,
    warped_from: int,
    rect: I32,
    base: U8,
    z: F32,
    flags: U8,
) -> None:  # pragma: no cover - compiled
    """The frame without noise: ``base`` colours, ``z`` optical depth (m) and ``flags``, in
    the pixels of ``rect`` = (v_lo, v_hi, u_lo, u_hi) (half-open; the whole frame: every
    pixel). Every pixel's values are the same to the bit whatever rectangle it is rendered
    in: the per-pixel arithmetic reads only that pixel's tables, and a row's all-floor test
    is made on the whole row.

    ``pairs`` is the floor texture with a 2-texel border of the border colour, one texel per
    uint32 (B | G << 8 | R << 16) and each packed with its right neighbour into a uint64,
    flattened, ``pairs_width`` a row; ``affine`` the 2x3 base_link -> texture pixel map of
    this pose (float32, row-major, unpadded texture); ``consts`` = (camera height m, wall
    height m, 0.25 / wall height, 0.8, 0.07 m, 0.45, wall gains B, G, R, background B, G, R).
    ``row_reach`` is each row's farthest floor distance (m, inf when a pixel has no floor),
    ``row_bins`` its (lowest, highest) azimuth bin: a row no wall comes before (the least
    wall distance of its bins, from a sparse table of minima made once per frame) is all
    floor, its classes, depth and colours are set without the per-pixel tests. ``row_x``:
    every row's floor points share one x (bit for bit), whose products are then made once
    per row (``_row_coords_x``). Rows from ``warped_from`` on hold their floor colours
    already (``FloorSampling.WARP``: sampled by ``cv2.warpPerspective``); only their classes,
    depth and the wall or background over the pixels that are not floor are set.
    Each row is a few short branch-free loops (classes, texture coordinates, taps, the
    three channels) over row buffers made once, so that they vectorise."""
    h, w = bins.shape
    thp = pairs.shape[0] // pairs_width
    base2 = base.reshape(h, w * 3)
    level = np.empty(w, np.float32)
    sel = np.empty(w, np.int32)
    wdr = np.empty(w, np.float32)
    shr = np.empty(w, np.float32)
    ax = np.zeros(w, np.float32)
    cy = np.zeros(w, np.float32)
    index = np.zeros(w, np.int32)
    q00 = np.zeros(w, np.uint32)
    q01 = np.zeros(w, np.uint32)
    q10 = np.zeros(w, np.uint32)
    q11 = np.zeros(w, np.uint32)
    nearest = _min_table(wall_dist)
    v_lo, v_hi, u_lo, u_hi = rect[0], rect[1], rect[2], rect[3]
    c_lo, c_hi = 3 * u_lo, 3 * u_hi
    for v in range(v_lo, v_hi):
        # no wall bin of the row nearer than its farthest floor point: every pixel is floor
        # (``_row_class``: floor unless the wall's distance is below the pixel's)
        if _range_min(nearest, row_bins[v, 0], row_bins[v, 1]) >= row_reach[v]:
            if v >= warped_from:
                _row_floor_only(floor_depth[v, u_lo:u_hi], z[v, u_lo:u_hi], flags[v, u_lo:u_hi])
                continue
            z[v, u_lo:u_hi] = floor_depth[v, u_lo:u_hi]
            flags[v, u_lo:u_hi] = FLOOR
            _coords(
                floor_x[v, u_lo:u_hi],
                floor_y[v, u_lo:u_hi],
                row_x,
                affine,
                pairs_width,
                thp,
                ax[u_lo:u_hi],
                cy[u_lo:u_hi],
                index[u_lo:u_hi],
            )
            _row_fetch(
                pairs,
                pairs_width,
                index[u_lo:u_hi],
                q00[u_lo:u_hi],
                q01[u_lo:u_hi],
                q10[u_lo:u_hi],
                q11[u_lo:u_hi],
            )
            _row_floor_colours(
                ax[u_lo:u_hi],
                cy[u_lo:u_hi],
                q00[u_lo:u_hi],
                q01[u_lo:u_hi],
                q10[u_lo:u_hi],
                q11[u_lo:u_hi],
                base2[v, c_lo:c_hi],
            )
            continue
        if v >= warped_from:
            _row_warped(
                bins[v, u_lo:u_hi],
                floor_dist[v, u_lo:u_hi],
                floor_depth[v, u_lo:u_hi],
                inv_horiz[v, u_lo:u_hi],
                slope[v, u_lo:u_hi],
                wall_dist,
                wall_shade,
                consts,
                z[v, u_lo:u_hi],
                flags[v, u_lo:u_hi],
                base2[v, c_lo:c_hi],
            )
            continue
        lo, hi = _row_classify(
            bins[v, u_lo:u_hi],
            floor_dist[v, u_lo:u_hi],
            floor_depth[v, u_lo:u_hi],
            inv_horiz[v, u_lo:u_hi],
            slope[v, u_lo:u_hi],
            wall_dist,
            wall_shade,
            consts,
            level[u_lo:u_hi],
            sel[u_lo:u_hi],
            z[v, u_lo:u_hi],
            flags[v, u_lo:u_hi],
            wdr[u_lo:u_hi],
            shr[u_lo:u_hi],
        )
        if hi > lo:  # texture taps only over the span of floor pixels
            lo, hi = lo + u_lo, hi + u_lo
            _coords(
                floor_x[v, lo:hi],
                floor_y[v, lo:hi],
                row_x,
                affine,
                pairs_width,
                thp,
                ax[lo:hi],
                cy[lo:hi],
                index[lo:hi],
            )
            _row_fetch(
                pairs, pairs_width, index[lo:hi], q00[lo:hi], q01[lo:hi], q10[lo:hi], q11[lo:hi]
            )
        _row_colours(
            consts,
            ax[u_lo:u_hi],
            cy[u_lo:u_hi],
            sel[u_lo:u_hi],
            level[u_lo:u_hi],
            q00[u_lo:u_hi],
            q01[u_lo:u_hi],
            q10[u_lo:u_hi],
            q11[u_lo:u_hi],
            base2[v, c_lo:c_hi],
        )
