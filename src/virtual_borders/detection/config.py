"""Parameters of the laser-spot detector and the value it returns.

Colours are OpenCV 8-bit HSV: hue 0..179 (degrees / 2), saturation and value 0..255. Pixel
coordinates are image pixels (u right, v down) of the colour image as given, with (0, 0) at the
centre of the top-left pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from virtual_borders.errors import ConfigError

__all__ = ["COLOUR_HUES", "DEFAULT_CONFIG", "DetectorConfig", "SpotDetection"]

#: Hue ranges (inclusive, OpenCV hue units 0..179) of the pointer colours :meth:`for_colour`
#: knows. Red wraps around 0; a 650 nm diode is at hue 0..5, a 532 nm green one at 55..65.
COLOUR_HUES: dict[str, tuple[tuple[int, int], ...]] = {
    "red": ((0, 8), (168, 179)),
    "green": ((45, 85),),
    "blue": ((100, 130),),
}


@dataclass(frozen=True)
class DetectorConfig:
    """Every knob of the pipeline of Sprute et al. (IRC 2019), with its unit.

    Attributes:
        hue_ranges: the pointer colour, as inclusive (low, high) OpenCV hue ranges (0..179).
        min_saturation: a colour pixel has saturation >= this (0..255). A red spot's rim on a
            light floor is the floor's light plus clipped red: on a floor at 190 DN its
            saturation is only (255 - 190) / 255 = 65, so this must stay well below that.
        clipped_hue_margin: a clipped pixel (V >= ``core_min_value``) is a colour pixel with a
            hue up to this far (hue units) outside ``hue_ranges``: once the pointer's channel
            clips, the hue is set by the other two channels, i.e. by the floor (a red spot on
            a light wood floor records hue 9..12).
        min_colour_value: a colour pixel has value V >= this (0..255).
        core_min_value: a pixel with V >= this (0..255) and saturation below
            ``core_max_saturation`` is a saturated (white or pale) core; the colour mask accepts
            it whatever its hue, so a white-core spot with a coloured rim is one blob. Where
            the strongest channel clips, the recorded hue is that of the clipped colour, not
            the light's: a red spot on a warm (wood) floor has a pale orange-yellow ring
            between its red rim and its white centre. A blob needs ``min_colour_fraction`` of
            true colour pixels, so a white specular highlight is not a spot.
        core_max_saturation: see ``core_min_value`` (0..255).
        min_colour_fraction: share (0..1) of a blob's pixels that must be colour pixels.
        local_window_px: side (odd, pixels) of the box over which the local mean of V is taken.
        local_offset: a pixel is locally bright when V - local mean > this (V units, 0..255).
        min_area_px, max_area_px: blob area limits in pixels (the paper's size filter; with
            depth the metric filter below does the real work, these are broad sanity limits).
        min_circularity: blob circularity (0..1, 1 = filled disc; the axis ratio of the blob's
            second moments times its fill of the moment ellipse) must be >= this.
        min_value: the paper's V threshold: V at the blob centre must be >= this (0..255).
        min_diameter_m, max_diameter_m: with depth, the spot's physical diameter (the major
            axis of its moment ellipse times depth over focal length) must lie in this range.
        blur_allowance_px: the optics' blur and the blooming of a saturated spot widen it by
            about this many pixels whatever its distance, so the upper limit is
            ``max_diameter_m`` plus this many pixels at the spot's depth (at 3 m one pixel of a
            525 px focal length is 5.7 mm, and a bright spot never covers less than ~4 px).
        search_window_px: side (pixels) of the square searched around ``near``; None searches
            the whole frame even when ``near`` is given.
        max_height_m: with depth and a camera mount, a spot whose 3-D point lies more than this
            (metres) above or below the floor plane of ``base_link`` is refused (red LEDs on
            furniture are not floor spots).
        full_frame_fraction: the fast path runs its stages once over the whole frame when its
            regions of interest would cover more than this share (0..1) of it; results are
            equal.
        working_width_px: a frame wider than this (pixels) is detected on a copy reduced to
            this width (OpenCV INTER_AREA, aspect kept; depth and intrinsics scaled with it) and
            the spot mapped back to the frame's pixels (:mod:`.scale`): the pixel limits above
            are tuned for 640 x 480 and hold for a phone photo's far larger spot only at that
            scale. None: every frame as it is (the pixel limits then apply at its own size).
        red_excess_offset: the red path of the candidate stage (0..255, or None: off, the
            paper's mask only): a pixel whose red excess R - max(G, B) (saturated at 0)
            exceeds its mean over the ``local_window_px`` box by more than this joins the blob
            mask whatever its hue and local brightness, and a blob's centroid weight is then
            the larger of its V contrast and this red contrast. It proposes the spots the AND
            mask misses (JPEG- or white-balance-shifted hues, a spot on a sun patch or a white
            floor whose V is clipped around it); meant for a verifier to judge (red pointer
            only).
        grey_offset: a second test of the red path (0..255, or None: off): a pixel whose grey
            level (B + G + R) // 3 exceeds its mean over the ``local_window_px`` box by more
            than this joins the red path's mask too (its contrast: the larger of the two). On
            a sun patch the red channel is clipped around the spot, so neither V nor the red
            excess rises there, but blooming lifts G and B; and a spot whose colour JPEG or
            the white balance took away is still brighter than its surround.
        max_candidates: only the first this many candidates (in the ranking order,
            brightest first; with ``peak_offset`` set, the order of :func:`.peaks.merged`)
            are kept and verified (None: all): the list handed to the verification stage
            stays short, so it stays cheap on a cluttered frame.
        peak_offset: the peak proposal (:mod:`.peaks`; DN 0..255, or None: off): a pixel
            whose 3 x 3 mean of red excess, of R or of V exceeds the mean of a ring around it
            (``peak_inner_px`` .. ``peak_outer_px``) by more than this, and is the largest
            such rise within 5 x 5 px, is a candidate of its own (1-2 px far spots, off-hue
            cores, a spot merged with a neighbour, a faint spot on a bright floor). Meant for
            a verifier to judge.
        peak_inner_px, peak_outer_px: half-sides (pixels) of the boxes whose difference is
            the ring the peak's 3 x 3 mean is compared with.
        max_peaks: at most this many peak proposals a frame (the strongest rises).
        peak_texture_px: None: the peaks are ranked by their rise; a half-side (pixels):
            by how far the rise stands out of the rises around it, (rise - their mean) /
            (their standard deviation + 1 DN) over the (2 peak_texture_px + 1) square box in
            the same channel (a faint spot on a plain floor ranks above the grains of a
            textured one; session 9).
        learned_peak_rank: with ``peak_texture_px`` set, the peaks are ranked instead by a
            logistic score over cheap cues at the peak (:mod:`.peak_rank`, the model in
            ``peak_rank.json``: the rise and its texture score in red excess, R and V, the
            share of R's rise that is red excess, V and its ring, clipping, how sharp the
            peak is, the channel; session 10).
        keep_default_detection: the default pipeline's own detection (:data:`DEFAULT_CONFIG`
            with this pointer colour, on the same frame) is always among the candidates, first,
            and the verifier is told which one it is; so the verified path sees every spot the
            paper's pipeline finds (it costs a second run of the default stages).
        verify: run the verification stage (:mod:`.verify`): every candidate is scored by
            the physical cues around it and refused below the verifier's threshold; the best
            score wins. False (the default): the paper's rule, the brightest candidate wins. A
            verifier wants looser pixel and blob thresholds (:meth:`verified`): it proposes
            more candidates and lets the verifier decide.
    """

    hue_ranges: tuple[tuple[int, int], ...] = COLOUR_HUES["red"]
    min_saturation: int = 50
    clipped_hue_margin: int = 3
    min_colour_value: int = 100
    core_min_value: int = 250
    core_max_saturation: int = 110
    min_colour_fraction: float = 0.15
    local_window_px: int = 41
    local_offset: int = 30
    min_area_px: float = 3.0
    max_area_px: float = 900.0
    min_circularity: float = 0.35
    min_value: int = 215
    min_diameter_m: float = 0.002
    max_diameter_m: float = 0.025
    blur_allowance_px: float = 3.0
    search_window_px: int | None = 160
    max_height_m: float = 0.10
    full_frame_fraction: float = 0.5
    working_width_px: int | None = 640
    red_excess_offset: int | None = None
    grey_offset: int | None = None
    max_candidates: int | None = None
    peak_offset: float | None = None
    peak_inner_px: int = 2
    peak_outer_px: int = 5
    max_peaks: int = 16
    peak_texture_px: int | None = None
    learned_peak_rank: bool = False
    keep_default_detection: bool = False
    verify: bool = False

    def __post_init__(self) -> None:
        if not self.hue_ranges:
            raise ConfigError("hue_ranges must hold at least one (low, high) range")
        for low, high in self.hue_ranges:
            if not (0 <= low <= high <= 179):
                raise ConfigError(f"hue range ({low}, {high}) must satisfy 0 <= low <= high <= 179")
        for name in (
            "min_saturation",
            "min_colour_value",
            "core_min_value",
            "core_max_saturation",
            "local_offset",
        ):
            _check_byte(name, getattr(self, name))
        _check_byte("min_value", self.min_value, low=1)
        if not 0.0 <= self.min_colour_fraction <= 1.0:
            raise ConfigError("min_colour_fraction must be in [0, 1]")
        if self.local_window_px < 3 or self.local_window_px % 2 == 0:
            raise ConfigError("local_window_px must be an odd number >= 3")
        if not 0.0 < self.min_area_px <= self.max_area_px:
            raise ConfigError("need 0 < min_area_px <= max_area_px")
        if not 0.0 <= self.min_circularity <= 1.0:
            raise ConfigError("min_circularity must be in [0, 1]")
        if not 0.0 <= self.min_diameter_m < self.max_diameter_m:
            raise ConfigError("need 0 <= min_diameter_m < max_diameter_m")
        if self.search_window_px is not None and self.search_window_px < 8:
            raise ConfigError("search_window_px must be >= 8 or None")
        if not (self.max_height_m > 0.0 and math.isfinite(self.max_height_m)):
            raise ConfigError("max_height_m must be a positive number of metres")
        if not 0.0 < self.full_frame_fraction <= 1.0:
            raise ConfigError("full_frame_fraction must be in (0, 1]")
        self._check_clipping_knobs()

    def _check_clipping_knobs(self) -> None:
        for name in ("red_excess_offset", "grey_offset"):
            if getattr(self, name) is not None:
                _check_byte(name, getattr(self, name))
        if self.max_candidates is not None and not (
            isinstance(self.max_candidates, int) and self.max_candidates >= 1
        ):
            raise ConfigError("max_candidates must be an integer >= 1 or None")
        if self.peak_offset is not None and not (
            math.isfinite(self.peak_offset) and 0.0 <= self.peak_offset <= 255.0
        ):
            raise ConfigError("peak_offset must be a number in [0, 255] or None")
        if not (1 <= self.peak_inner_px < self.peak_outer_px <= 32):
            raise ConfigError("need 1 <= peak_inner_px < peak_outer_px <= 32")
        if not (isinstance(self.max_peaks, int) and self.max_peaks >= 1):
            raise ConfigError("max_peaks must be an integer >= 1")
        if self.peak_texture_px is not None and not (
            isinstance(self.peak_texture_px, int) and 1 <= self.peak_texture_px <= 64
        ):
            raise ConfigError("peak_texture_px must be an integer in [1, 64] or None")
        if self.learned_peak_rank and self.peak_texture_px is None:
            raise ConfigError("learned_peak_rank needs peak_texture_px (its cues use it)")
        if not (isinstance(self.clipped_hue_margin, int) and 0 <= self.clipped_hue_margin <= 30):
            raise ConfigError("clipped_hue_margin must be an integer in [0, 30]")
        if not (self.blur_allowance_px >= 0.0 and math.isfinite(self.blur_allowance_px)):
            raise ConfigError("blur_allowance_px must be a finite number of pixels >= 0")
        if self.working_width_px is not None and not (
            isinstance(self.working_width_px, int) and self.working_width_px >= 64
        ):
            raise ConfigError("working_width_px must be an integer >= 64 or None")

    @property
    def red_path(self) -> bool:
        """Whether the red path runs (``red_excess_offset`` or ``grey_offset`` set)."""
        return self.red_excess_offset is not None or self.grey_offset is not None

    @classmethod
    def for_colour(cls, colour: str, **overrides: object) -> DetectorConfig:
        """The default configuration for a pointer colour in :data:`COLOUR_HUES`."""
        try:
            hues = COLOUR_HUES[colour.lower()]
        except KeyError:
            known = ", ".join(sorted(COLOUR_HUES))
            raise ConfigError(f"unknown pointer colour {colour!r} (known: {known})") from None
        return cls(hue_ranges=hues, **overrides)  # type: ignore[arg-type]

    @classmethod
    def verified(cls, **overrides: object) -> DetectorConfig:
        """Loose pixel and blob thresholds that propose more candidates, and the verification
        stage on: the red path (red excess and grey level above their surround, 20 each)
        proposes spots the AND mask misses, elongated spots pass (``max_diameter_m`` 6 cm),
        the peak proposal (:mod:`.peaks`, rises of 8 DN over a 2-5 px ring, the 16 that stand
        out most from the rises within 10 px) adds small and off-hue spots,
        the default pipeline's own detection is always a candidate, and the first 32
        candidates (the default's detection, then blobs, brightest first, and peaks, best
        first, alternately) are verified."""
        loose: dict[str, object] = {
            "min_saturation": 25,
            "clipped_hue_margin": 10,
            "min_colour_fraction": 0.0,
            "min_circularity": 0.1,
            "core_min_value": 230,
            "max_area_px": 3000.0,
            "local_offset": 20,
            "min_value": 200,
            "max_diameter_m": 0.06,
            "red_excess_offset": 20,
            "grey_offset": 20,
            "peak_offset": 8.0,
            "max_peaks": 16,
            "peak_texture_px": 10,
            "keep_default_detection": True,
            "max_candidates": 32,
            "verify": True,
        }
        loose.update(overrides)
        return cls(**loose)  # type: ignore[arg-type]

    @classmethod
    def red(cls) -> DetectorConfig:
        """A red (650 nm) pointer: the paper's case and the default."""
        return cls.for_colour("red")

    @classmethod
    def green(cls) -> DetectorConfig:
        """A green (532 nm) pointer."""
        return cls.for_colour("green")


def _check_byte(name: str, value: int, low: int = 0) -> None:
    if not (isinstance(value, int) and low <= value <= 255):
        raise ConfigError(f"{name} must be an integer in [{low}, 255], got {value!r}")


#: The default (red pointer) configuration.
DEFAULT_CONFIG = DetectorConfig()


@dataclass(frozen=True)
class SpotDetection:
    """One blob that passed every stage.

    Attributes:
        u, v: sub-pixel centroid in pixels (weighted by V minus its local mean).
        value: V (0..255) at the pixel nearest the centroid.
        area_px: blob area in pixels.
        circularity: 0..1, 1 for a filled disc (see :class:`DetectorConfig`).
        diameter_m: physical diameter in metres when depth was available at the spot, else None.
        depth_m: the spot's depth (optical z, metres) used for ``diameter_m``, else None.
        score: the verifier's score (0..1) when the verification stage ran, else None.
    """

    u: float
    v: float
    value: int
    area_px: float
    circularity: float
    diameter_m: float | None = None
    depth_m: float | None = None
    score: float | None = None
