"""The detector's configuration as a YAML file (what ``vborders detect calibrate`` writes and
``vborders detect --config``, the simulator and the ROS node's ``detector_config`` parameter
load).

The file holds one mapping ``detector:`` with any of :class:`DetectorConfig`'s fields (the
others keep their defaults; ``hue_ranges`` is a list of [low, high] pairs) and, optionally,
``verifier:`` (a :class:`~virtual_borders.detection.verify.Verifier` as plain numbers).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import yaml

from virtual_borders.atomic import write_text_atomic
from virtual_borders.detection.config import DetectorConfig
from virtual_borders.detection.verify import Verifier
from virtual_borders.errors import ConfigError

__all__ = ["config_to_dict", "load_detector_config", "save_detector_config"]


def config_to_dict(config: DetectorConfig) -> dict[str, object]:
    """Every field of ``config`` as YAML-ready values."""
    out: dict[str, object] = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.name == "hue_ranges":
            value = [[int(lo), int(hi)] for lo, hi in value]
        out[f.name] = value
    return out


def save_detector_config(
    path: Path | str, config: DetectorConfig, verifier: Verifier | None = None
) -> None:
    """Write ``config`` (and ``verifier``) to ``path`` atomically."""
    data: dict[str, object] = {"detector": config_to_dict(config)}
    if verifier is not None:
        data["verifier"] = verifier.to_dict()
    write_text_atomic(path, yaml.safe_dump(data, sort_keys=False))


def load_detector_config(path: Path | str) -> tuple[DetectorConfig, Verifier | None]:
    """The configuration (and verifier, None when the file has none) in ``path``;
    ConfigError naming the file for anything unreadable, unknown or out of range."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read the detector config: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("detector"), dict):
        raise ConfigError(f"{path}: a detector config needs a 'detector:' mapping")
    fields = {f.name for f in dataclasses.fields(DetectorConfig)}
    given: dict[str, object] = dict(data["detector"])
    unknown = sorted(set(given) - fields)
    if unknown:
        raise ConfigError(f"{path}: unknown detector setting(s): {', '.join(unknown)}")
    if "hue_ranges" in given:
        ranges = given["hue_ranges"]
        try:
            if not isinstance(ranges, list | tuple):
                raise TypeError
            given["hue_ranges"] = tuple((int(lo), int(hi)) for lo, hi in ranges)
        except (TypeError, ValueError):
            raise ConfigError(f"{path}: hue_ranges must be a list of [low, high]") from None
    try:
        config = DetectorConfig(**given)  # type: ignore[arg-type]  # checked by __post_init__
    except TypeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    verifier = Verifier.from_dict(data["verifier"]) if "verifier" in data else None
    return config, verifier
