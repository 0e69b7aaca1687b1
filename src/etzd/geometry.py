"""The Stewart platform model: an immutable description of a 6-6 hexapod.

Frames (paper Appendix): {O1} fixed to the base with its origin at the base
centre; {O2} fixed to the mobile platform with its origin at the platform
centre, which sits at ``c_home = [0, 0, home_height]`` in the home pose.
Leg ``i`` joins base joint ``a_i`` (in {O1}) to platform joint ``b'_i`` (in {O2}).
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import kinematics
from ._core import layout as L
from ._io import atomic_write_text
from .errors import ConfigError, EtzdError, GeometryError

__all__ = ["StewartPlatform"]

_DEFAULTS = dict(
    base_radius=0.5,
    platform_radius=0.3,
    base_half_angle_deg=15.0,
    platform_half_angle_deg=15.0,
    home_height=0.5,
    stroke=0.16,
    max_leg_speed=0.5,
)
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


def _frozen_array(value, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise GeometryError(f"{name}: expected numbers of shape {shape}, got {value!r}") from None
    if arr.shape != shape:
        raise GeometryError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{name}: contains a non-finite value")
    arr.setflags(write=False)
    return arr


def _per_leg(value, name: str) -> np.ndarray:
    try:
        value = np.broadcast_to(np.asarray(value, dtype=float), (6,))
    except (TypeError, ValueError):
        raise GeometryError(f"{name}: expected a number or 6 numbers (m), got {value!r}") from None
    return _frozen_array(value, (6,), name)


def _check_joints(joints: np.ndarray, name: str, scale: float) -> None:
    for i in range(6):
        for j in range(i + 1, 6):
            if np.linalg.norm(joints[i] - joints[j]) < 1e-9 * scale:
                raise GeometryError(f"{name}: joints {i + 1} and {j + 1} coincide at {joints[i].tolist()}")
    centred = joints - joints.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    if s[1] < 1e-9 * scale:
        raise GeometryError(f"{name}: all six joints are collinear")


@dataclass(frozen=True, eq=False)
class StewartPlatform:
    """An immutable 6-6 Stewart platform.

    Parameters
    ----------
    base_joints : array_like, shape (6, 3)
        ``a_i`` in the base frame {O1}, m.
    platform_joints : array_like, shape (6, 3)
        ``b'_i`` in the platform frame {O2}, m.
    home_height : float
        Height of the platform centre above the base centre in the home pose, m.
    min_leg_length, max_leg_length : array_like, shape (6,)
        Stroke limits of each leg, m.
    max_leg_speed : float
        Leg speed limit, m/s.
    max_condition : float
        Poses whose exact-Jacobian condition number exceeds this are rejected
        as near-singular.
    fk_tolerance : float
        Newton-step tolerance of the forward kinematics, m / rad.
    fk_max_iterations : int
        Iteration limit of the forward kinematics.
    name : str
        A label used in reports.
    min_leg_clearance : float
        Geometries whose leg segments come closer than this at the home pose
        (see :func:`etzd.kinematics.leg_clearance`) are rejected, m.  The default
        1e-6 m refuses legs that meet; 0 turns the check off.
    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    home_height: float
    min_leg_length: np.ndarray
    max_leg_length: np.ndarray
    max_leg_speed: float = 0.5
    max_condition: float = 1000.0
    fk_tolerance: float = 1e-12
    fk_max_iterations: int = 50
    name: str = "custom"
    min_leg_clearance: float = 1e-6
    model: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        a = _frozen_array(self.base_joints, (6, 3), "base_joints")
        b = _frozen_array(self.platform_joints, (6, 3), "platform_joints")
        lo = _per_leg(self.min_leg_length, "min_leg_length")
        hi = _per_leg(self.max_leg_length, "max_leg_length")
        for name in ("home_height", "max_leg_speed", "max_condition", "fk_tolerance"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise GeometryError(f"{name}: expected a positive finite number, got {value!r}")
        clearance = self.min_leg_clearance
        if isinstance(clearance, bool) or not isinstance(clearance, (int, float)) or not 0 <= clearance < math.inf:
            raise GeometryError(f"min_leg_clearance: expected a finite number >= 0 (m), got {clearance!r}")
        object.__setattr__(self, "min_leg_clearance", float(clearance))
        if not isinstance(self.fk_max_iterations, int) or self.fk_max_iterations < 1:
            raise GeometryError(f"fk_max_iterations: expected a positive integer, got {self.fk_max_iterations!r}")
        for attr, value in (("base_joints", a), ("platform_joints", b), ("min_leg_length", lo), ("max_leg_length", hi)):
            object.__setattr__(self, attr, value)
        for attr in ("home_height", "max_leg_speed", "max_condition", "fk_tolerance"):
            object.__setattr__(self, attr, float(getattr(self, attr)))
        scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), self.home_height)
        _check_joints(a, "base_joints", scale)
        _check_joints(b, "platform_joints", scale)
        for i in range(6):
            if not 0 < lo[i] < hi[i]:
                raise GeometryError(f"leg {i + 1}: stroke [{lo[i]}, {hi[i]}] m is not 0 < min < max")
        model = np.zeros(L.MODEL_SIZE)
        model[L.OFF_A : L.OFF_A + 18] = a.ravel()
        model[L.OFF_B : L.OFF_B + 18] = b.ravel()
        model[L.OFF_C + 2] = self.home_height
        model[L.OFF_LMIN : L.OFF_LMIN + 6] = lo
        model[L.OFF_LMAX : L.OFF_LMAX + 6] = hi
        model[L.OFF_TOL] = self.fk_tolerance
        model[L.OFF_MAXIT] = self.fk_max_iterations
        model.setflags(write=False)
        object.__setattr__(self, "model", model)
        self._check_home()

    def _check_home(self) -> None:
        home = self.home_leg_lengths
        for i in range(6):
            if not self.min_leg_length[i] <= home[i] <= self.max_leg_length[i]:
                raise GeometryError(
                    f"home pose outside the stroke: leg {i + 1} length {home[i]:.6f} m not in "
                    f"[{self.min_leg_length[i]:.6f}, {self.max_leg_length[i]:.6f}] m"
                )
        cond = self.condition_number(np.zeros(6))
        if not cond <= self.max_condition:
            raise GeometryError(
                f"the Jacobian at the home pose is singular or near-singular "
                f"(condition number {cond:.4g} > max_condition {self.max_condition:.4g})"
            )
        distance, (i, j) = kinematics.closest_legs(self, np.zeros(6))
        if distance < self.min_leg_clearance:
            raise GeometryError(
                f"legs {i + 1} and {j + 1} meet at the home pose: their segments are {float(distance):.3g} m apart "
                f"(min_leg_clearance {self.min_leg_clearance:.3g} m)"
            )

    # ------------------------------------------------------------------ constructors

    @classmethod
    def symmetric(
        cls,
        base_radius: float = 0.5,
        platform_radius: float = 0.3,
        base_half_angle_deg: float = 15.0,
        platform_half_angle_deg: float = 15.0,
        home_height: float = 0.5,
        stroke: float = 0.16,
        max_leg_speed: float = 0.5,
        **options,
    ) -> StewartPlatform:
        """A symmetric 6-6 platform in the usual zig-zag layout; its legs never intersect.

        Base joint ``i`` (``k = i // 2``, ``s = -1, +1`` for even, odd ``i``) is at
        angle ``120 k + s * base_half_angle_deg`` on ``base_radius``; its leg
        goes to the platform joint at ``120 k + s * (60 - platform_half_angle_deg)``
        on ``platform_radius``, the nearest one, so that the two legs leaving a base
        pair diverge to two different platform pairs, ``120 k + 60 +- platform_half_angle_deg``.
        Both half angles must lie in (0, 60) deg: each leg then stays inside its own
        60-degree sector about the vertical axis, so no two legs can meet.
        ``stroke`` is the half-range of every leg about its home length, m.
        Other keyword arguments are passed to the constructor.
        """
        for name, value in (("base_radius", base_radius), ("platform_radius", platform_radius), ("stroke", stroke)):
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise GeometryError(f"{name}: expected a positive finite number, got {value!r}")
        for name, value in (
            ("base_half_angle_deg", base_half_angle_deg),
            ("platform_half_angle_deg", platform_half_angle_deg),
        ):
            if not isinstance(value, (int, float)) or not 0.0 < value < 60.0:
                raise GeometryError(f"{name}: expected a number in (0, 60) deg (legs would cross), got {value!r}")
        k = np.repeat(np.arange(3), 2)
        s = np.tile([-1.0, 1.0], 3)
        base_deg = 120.0 * k + s * base_half_angle_deg
        plat_deg = 120.0 * k + s * (60.0 - platform_half_angle_deg)

        def ring(radius: float, deg: np.ndarray) -> np.ndarray:
            rad = np.radians(deg)
            return np.column_stack([radius * np.cos(rad), radius * np.sin(rad), np.zeros(6)])

        a, b = ring(base_radius, base_deg), ring(platform_radius, plat_deg)
        if not isinstance(home_height, (int, float)) or not math.isfinite(home_height) or home_height <= 0:
            raise GeometryError(f"home_height: expected a positive finite number, got {home_height!r}")
        home = np.linalg.norm(b + [0.0, 0.0, home_height] - a, axis=1)
        options.setdefault("name", "symmetric")
        return cls(a, b, float(home_height), home - stroke, home + stroke, max_leg_speed=max_leg_speed, **options)

    @classmethod
    def default(cls) -> StewartPlatform:
        """The DESIGN.md default: radii 0.5 / 0.3 m, half angles 15 deg, home height 0.5 m.

        Zig-zag legs (see :meth:`symmetric`), every home leg 0.574624 m, exact-Jacobian
        condition number 6.6667 at home.  Stroke +-0.16 m about the home length: the
        ellipse task needs 0.149391 m (leg 2), the rhomboid 0.091264 m (leg 6).  Leg speed
        limit 0.5 m/s.
        """
        return cls.symmetric(**_DEFAULTS, name="default")

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> StewartPlatform:
        """Read a platform from a TOML file (a ``[platform]`` table, or top-level keys).

        Either explicit ``base_joints`` and ``platform_joints`` (6 rows of 3
        numbers, m) or the parameters of :meth:`symmetric`; the stroke as
        ``stroke`` (half-range about the home length) or per-leg
        ``min_leg_length`` / ``max_leg_length``.
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: not valid TOML: {exc}") from None
        return cls.from_dict(data.get("platform", data), source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> StewartPlatform:
        """Build a platform from the fields :meth:`from_toml` accepts; errors name ``source``."""
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a table of platform fields")
        unknown = sorted(set(data) - _TOML_FIELDS)
        if unknown:
            raise ConfigError(f"{source}: unknown field {unknown[0]!r} (known: {', '.join(sorted(_TOML_FIELDS))})")
        try:
            return cls._from_fields(dict(data))
        except EtzdError as exc:
            raise ConfigError(f"{source}: {exc}") from None
        except TypeError as exc:
            raise ConfigError(f"{source}: {exc}") from None

    @classmethod
    def _from_fields(cls, data: dict) -> StewartPlatform:
        explicit = "base_joints" in data or "platform_joints" in data
        ring_keys = ("base_radius", "platform_radius", "base_half_angle_deg", "platform_half_angle_deg")
        if explicit and any(k in data for k in ring_keys):
            raise GeometryError("give either base_joints/platform_joints or the symmetric parameters, not both")
        has_limits = "min_leg_length" in data or "max_leg_length" in data
        if has_limits and "stroke" in data:
            raise GeometryError("give either stroke or min_leg_length/max_leg_length, not both")
        for key, value in data.items():
            if key != "name" and isinstance(value, str):
                raise GeometryError(f"field {key!r}: expected a number, got the string {value!r}")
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
        height = data.pop("home_height")
        if not isinstance(height, (int, float)) or isinstance(height, bool):
            raise GeometryError(f"home_height: expected a number, got {height!r}")
        if not has_limits:
            stroke = data.pop("stroke", _DEFAULTS["stroke"])
            if not isinstance(stroke, (int, float)) or not math.isfinite(stroke) or stroke <= 0:
                raise GeometryError(f"stroke: expected a positive finite number, got {stroke!r}")
            home = np.linalg.norm(b + [0.0, 0.0, float(height)] - a, axis=1)
            data["min_leg_length"], data["max_leg_length"] = home - stroke, home + stroke
        for key in ("min_leg_length", "max_leg_length"):
            if key not in data:
                raise GeometryError(f"missing field {key!r} (give both min_leg_length and max_leg_length)")
        return cls(a, b, float(height), **data)

    def to_toml(self, path: str | os.PathLike) -> Path:
        """Write this platform as TOML (explicit joints; reads back identical with :meth:`from_toml`)."""

        def vec(v) -> str:
            return "[" + ", ".join(repr(float(x)) for x in v) + "]"

        lines = [
            "[platform]",
            f"name = {json.dumps(self.name, ensure_ascii=False)}",
            f"home_height = {self.home_height!r}",
            f"max_leg_speed = {self.max_leg_speed!r}",
            f"max_condition = {self.max_condition!r}",
            f"min_leg_clearance = {self.min_leg_clearance!r}",
            f"fk_tolerance = {self.fk_tolerance!r}",
            f"fk_max_iterations = {self.fk_max_iterations}",
            "base_joints = [" + ", ".join(vec(r) for r in self.base_joints) + "]",
            "platform_joints = [" + ", ".join(vec(r) for r in self.platform_joints) + "]",
            f"min_leg_length = {vec(self.min_leg_length)}",
            f"max_leg_length = {vec(self.max_leg_length)}",
        ]
        return atomic_write_text(path, "\n".join(lines) + "\n")

    # ------------------------------------------------------------------ kinematics

    @property
    def home_leg_lengths(self) -> np.ndarray:
        """Leg lengths at the home pose, shape (6,), m."""
        return self.leg_lengths(np.zeros(6))

    def leg_vectors(self, pose) -> np.ndarray:
        """See :func:`etzd.kinematics.leg_vectors`."""
        return kinematics.leg_vectors(self, pose)

    def leg_lengths(self, pose) -> np.ndarray:
        """See :func:`etzd.kinematics.leg_lengths`."""
        return kinematics.leg_lengths(self, pose)

    def jacobian(self, pose, kind: str = "exact") -> np.ndarray:
        """See :func:`etzd.kinematics.jacobian`."""
        return kinematics.jacobian(self, pose, kind)

    def forward_kinematics(self, lengths, guess=None) -> np.ndarray:
        """See :func:`etzd.kinematics.forward_kinematics`."""
        return kinematics.forward_kinematics(self, lengths, guess)

    def condition_number(self, pose, kind: str = "exact"):
        """See :func:`etzd.kinematics.condition_number`."""
        return kinematics.condition_number(self, pose, kind)

    def check_pose(self, pose, max_condition: float | None = None) -> None:
        """See :func:`etzd.kinematics.check_pose`."""
        kinematics.check_pose(self, pose, max_condition)

    def check_path(
        self, poses, twists=None, times=None, *, max_condition: float | None = None, what: str = "pose"
    ) -> None:
        """See :func:`etzd.kinematics.check_path`."""
        kinematics.check_path(self, poses, twists, times, max_condition=max_condition, what=what)

    def leg_clearance(self, pose):
        """See :func:`etzd.kinematics.leg_clearance`."""
        return kinematics.leg_clearance(self, pose)

    # ------------------------------------------------------------------ comparison, text

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StewartPlatform):
            return NotImplemented
        arrays = ("base_joints", "platform_joints", "min_leg_length", "max_leg_length")
        scalars = (
            "home_height",
            "max_leg_speed",
            "max_condition",
            "min_leg_clearance",
            "fk_tolerance",
            "fk_max_iterations",
            "name",
        )
        return all(np.array_equal(getattr(self, k), getattr(other, k)) for k in arrays) and all(
            getattr(self, k) == getattr(other, k) for k in scalars
        )

    __hash__ = None  # type: ignore[assignment]

    def describe(self) -> str:
        """A human-readable summary: joints, stroke, home leg lengths, conditioning."""
        home = self.home_leg_lengths
        rows = [
            f"Stewart platform {self.name!r} (6-6)",
            f"  home height        {self.home_height:.6g} m",
            f"  leg speed limit    {self.max_leg_speed:.6g} m/s",
            f"  cond(A) at home    {self.condition_number(np.zeros(6)):.6g} (limit {self.max_condition:.6g})",
            "  leg  base joint a_i (m)              platform joint b'_i (m)          home length  stroke (m)",
        ]
        for i in range(6):
            a, b = self.base_joints[i], self.platform_joints[i]
            rows.append(
                f"  {i + 1:>3}  [{a[0]:+.4f}, {a[1]:+.4f}, {a[2]:+.4f}]  [{b[0]:+.4f}, {b[1]:+.4f}, {b[2]:+.4f}]"
                f"  {home[i]:.6f}     [{self.min_leg_length[i]:.4f}, {self.max_leg_length[i]:.4f}]"
            )
        return "\n".join(rows)
