"""Platform files: a TOML file or a table of fields in, explicit joints out (:meth:`StewartPlatform.from_toml`)."""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path

import numpy as np

from .._io import atomic_write_text
from .._validate import describe, file_limit, read_bounded
from ..errors import ConfigError, EtzdError, GeometryError
from ._fields import _frozen_array, _length
from ._symmetric import _DEFAULTS

_TOML_FIELDS = {
    "name",
    "base_joints",
    "platform_joints",
    "home_height",
    "stroke",
    "min_leg_length",
    "max_leg_length",
    "max_leg_speed",
    "max_condition",
    "min_leg_clearance",
    "fk_tolerance",
    "fk_max_iterations",
    "base_radius",
    "platform_radius",
    "base_half_angle_deg",
    "platform_half_angle_deg",
}


#: Largest accepted platform file, bytes: a platform is a few KiB of TOML, and tomllib parses about
#: 4 MB/s, so 1 MiB bounds the parse to a quarter of a second.  ``ETZD_MAX_FILE_MIB`` raises it.
MAX_PLATFORM_FILE_BYTES = 2**20


def read_toml(cls, path: str | os.PathLike):
    """The platform of ``cls`` read from a TOML file, as :meth:`StewartPlatform.from_toml` documents."""
    path = Path(path)
    limit = file_limit(MAX_PLATFORM_FILE_BYTES)
    text = read_bounded(path, "a platform TOML file", ConfigError, max_bytes=limit)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path}: not valid TOML: arrays or tables nested too deeply") from None
    if not data or data.get("platform") == {}:
        raise ConfigError(f"{path}: no platform fields (an empty file?); the default platform needs no file")
    if "platform" not in data:
        return cls.from_dict(data, source=str(path))
    outside = [key for key in data if key != "platform"]
    if outside:
        raise ConfigError(
            f"{path}: top-level key {outside[0]!r} outside the [platform] table "
            "(put every field in [platform], or drop the table header)"
        )
    return cls.from_dict(data["platform"], source=str(path))


def from_dict(cls, data: dict, source: str = "<dict>"):
    """The platform of ``cls`` built from a table of fields, as :meth:`StewartPlatform.from_dict` documents."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a table of platform fields, got {describe(data)}")
    unknown = sorted((key for key in data if key not in _TOML_FIELDS), key=str)
    if unknown:
        raise ConfigError(f"{source}: unknown field {unknown[0]!r} (known: {', '.join(sorted(_TOML_FIELDS))})")
    try:
        return _from_fields(cls, dict(data))
    except EtzdError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def _from_fields(cls, data: dict):
    explicit = "base_joints" in data or "platform_joints" in data
    ring_keys = ("base_radius", "platform_radius", "base_half_angle_deg", "platform_half_angle_deg")
    if explicit and any(k in data for k in ring_keys):
        raise GeometryError("give either base_joints/platform_joints or the symmetric parameters, not both")
    has_limits = "min_leg_length" in data or "max_leg_length" in data
    if has_limits and "stroke" in data:
        raise GeometryError("give either stroke or min_leg_length/max_leg_length, not both")
    data.setdefault("name", "custom")
    if not explicit:
        params = {k: data.pop(k) for k in list(data) if k in _DEFAULTS}
        if has_limits:
            raise GeometryError("min_leg_length/max_leg_length need explicit base_joints/platform_joints")
        return cls.symmetric(**{**_DEFAULTS, **params}, **data)
    for key in ("base_joints", "platform_joints", "home_height"):
        if key not in data:
            raise GeometryError(f"missing field {key!r}")
    a = _frozen_array(data.pop("base_joints"), (6, 3), "base_joints")
    b = _frozen_array(data.pop("platform_joints"), (6, 3), "platform_joints")
    height = _length("home_height", data.pop("home_height"))
    if not has_limits:
        stroke = _length("stroke", data.pop("stroke", _DEFAULTS["stroke"]))
        home = np.linalg.norm(b + [0.0, 0.0, height] - a, axis=1)
        data["min_leg_length"], data["max_leg_length"] = home - stroke, home + stroke
    for key in ("min_leg_length", "max_leg_length"):
        if key not in data:
            raise GeometryError(f"missing field {key!r} (give both min_leg_length and max_leg_length)")
    return cls(a, b, height, **data)


def write_toml(platform, path: str | os.PathLike) -> Path:
    """Write ``platform`` as TOML, as :meth:`StewartPlatform.to_toml` documents."""

    def vec(v) -> str:
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    lines = [
        "[platform]",
        f"name = {json.dumps(platform.name, ensure_ascii=False)}",
        f"home_height = {platform.home_height!r}",
        f"max_leg_speed = {platform.max_leg_speed!r}",
        f"max_condition = {platform.max_condition!r}",
        f"min_leg_clearance = {platform.min_leg_clearance!r}",
        f"fk_tolerance = {platform.fk_tolerance!r}",
        f"fk_max_iterations = {platform.fk_max_iterations}",
        "base_joints = [" + ", ".join(vec(r) for r in platform.base_joints) + "]",
        "platform_joints = [" + ", ".join(vec(r) for r in platform.platform_joints) + "]",
        f"min_leg_length = {vec(platform.min_leg_length)}",
        f"max_leg_length = {vec(platform.max_leg_length)}",
    ]
    return atomic_write_text(path, "\n".join(lines) + "\n")
