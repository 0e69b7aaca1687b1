"""The Stewart platform model: an immutable description of a 6-6 hexapod.

Frames (paper Appendix): {O1} fixed to the base with its origin at the base
centre; {O2} fixed to the mobile platform with its origin at the platform
centre, which sits at ``c_home = [0, 0, home_height]`` in the home pose.
Leg ``i`` joins base joint ``a_i`` (in {O1}) to platform joint ``b'_i`` (in {O2}).
"""

from __future__ import annotations

import json
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import kinematics
from ._core import layout as L
from ._io import atomic_write_text
from ._validate import (
    MAX_POSITION,
    MAX_RATE,
    as_float_array,
    describe,
    file_limit,
    integer,
    non_negative_number,
    number_in_range,
    one_line_text,
    positive_number,
    read_bounded,
    real_array,
)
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


#: Largest accepted platform file, bytes: a platform is a few KiB of TOML, and tomllib parses about
#: 4 MB/s, so 1 MiB bounds the parse to a quarter of a second.  ``ETZD_MAX_FILE_MIB`` raises it.
MAX_PLATFORM_FILE_BYTES = 2**20
#: Largest accepted Newton tolerance, m / rad: a looser one would return a wrong pose as converged.
MAX_FK_TOLERANCE = 1e-3
#: Largest accepted Newton iteration limit (it converges in under 10 from any pose it can reach).
MAX_FK_ITERATIONS = 10_000


def _frozen_array(value, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = as_float_array(name, value, GeometryError, shape=shape, max_abs=MAX_POSITION, unit="m")
    arr.setflags(write=False)
    return arr


def _per_leg(value, name: str) -> np.ndarray:
    expected = f"{name}: expected a number or 6 numbers (m)"
    if isinstance(value, (bool, np.bool_, str, bytes, dict)) or value is None:
        raise GeometryError(f"{expected}, got {describe(value)}")
    arr = real_array(name, value, GeometryError, wanted="() or (6,)")
    if arr.ndim > 1:
        raise GeometryError(f"{expected}, got shape {arr.shape}")
    if arr.ndim == 1 and arr.shape != (6,):
        raise GeometryError(f"{expected}, got {arr.shape[0]} values")
    return _frozen_array(np.broadcast_to(arr, (6,)), (6,), name)


def _length(name: str, value) -> float:
    return positive_number(name, value, GeometryError, maximum=MAX_POSITION, unit="m")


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
        checked = dict(
            base_joints=a,
            platform_joints=b,
            min_leg_length=lo,
            max_leg_length=hi,
            home_height=_length("home_height", self.home_height),
            max_leg_speed=positive_number("max_leg_speed", self.max_leg_speed, GeometryError, maximum=MAX_RATE),
            max_condition=positive_number("max_condition", self.max_condition, GeometryError),
            fk_tolerance=positive_number("fk_tolerance", self.fk_tolerance, GeometryError, maximum=MAX_FK_TOLERANCE),
            fk_max_iterations=integer(
                "fk_max_iterations", self.fk_max_iterations, GeometryError, minimum=1, maximum=MAX_FK_ITERATIONS
            ),
            min_leg_clearance=non_negative_number(
                "min_leg_clearance", self.min_leg_clearance, GeometryError, maximum=MAX_POSITION, unit="m"
            ),
            name=one_line_text("name", self.name, GeometryError),
        )
        for attr, value in checked.items():
            object.__setattr__(self, attr, value)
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

        Parameters
        ----------
        base_radius, platform_radius : float
            Radii of the base and platform joint circles, m.
        base_half_angle_deg, platform_half_angle_deg : float
            Half the angle between the two joints of a pair, deg, in (0, 60).
        home_height : float
            Height of the platform centre above the base at the home pose, m.
        stroke : float
            Half-range of every leg about its home length, m.
        max_leg_speed : float
            The legs' speed limit, m/s.
        **options
            Further fields of the constructor (``max_condition``, ``name``, ...).

        Returns
        -------
        StewartPlatform

        Raises
        ------
        GeometryError
            For a length that is not positive and finite, or a half angle outside (0, 60) deg.
        """
        base_radius, platform_radius = _length("base_radius", base_radius), _length("platform_radius", platform_radius)
        stroke, home_height = _length("stroke", stroke), _length("home_height", home_height)
        why = "legs would cross"
        base_half_angle_deg = number_in_range(
            "base_half_angle_deg", base_half_angle_deg, 0.0, 60.0, GeometryError, unit="deg", why=why
        )
        platform_half_angle_deg = number_in_range(
            "platform_half_angle_deg", platform_half_angle_deg, 0.0, 60.0, GeometryError, unit="deg", why=why
        )
        k = np.repeat(np.arange(3), 2)
        s = np.tile([-1.0, 1.0], 3)
        base_deg = 120.0 * k + s * base_half_angle_deg
        plat_deg = 120.0 * k + s * (60.0 - platform_half_angle_deg)

        def ring(radius: float, deg: np.ndarray) -> np.ndarray:
            rad = np.radians(deg)
            return np.column_stack([radius * np.cos(rad), radius * np.sin(rad), np.zeros(6)])

        a, b = ring(base_radius, base_deg), ring(platform_radius, plat_deg)
        home = np.linalg.norm(b + [0.0, 0.0, home_height] - a, axis=1)
        options.setdefault("name", "symmetric")
        return cls(a, b, home_height, home - stroke, home + stroke, max_leg_speed=max_leg_speed, **options)

    @classmethod
    def default(cls) -> StewartPlatform:
        """The default geometry of the design (docs/design.md): radii 0.5 / 0.3 m, half angles 15 deg,
        home height 0.5 m.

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

        Parameters
        ----------
        path : path-like
            The TOML file (at most 64 MiB of UTF-8 text).

        Returns
        -------
        StewartPlatform

        Raises
        ------
        ConfigError
            Naming the file and the field, for a file that cannot be read, is not TOML or holds a
            geometry that cannot exist.
        """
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

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> StewartPlatform:
        """Build a platform from the fields :meth:`from_toml` accepts.

        Parameters
        ----------
        data : dict
            The fields, as in a TOML file's ``[platform]`` table.
        source : str
            What the fields came from, named in error messages.

        Returns
        -------
        StewartPlatform

        Raises
        ------
        ConfigError
            Naming ``source`` and the field.
        """
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a table of platform fields, got {describe(data)}")
        unknown = sorted((key for key in data if key not in _TOML_FIELDS), key=str)
        if unknown:
            raise ConfigError(f"{source}: unknown field {unknown[0]!r} (known: {', '.join(sorted(_TOML_FIELDS))})")
        try:
            return cls._from_fields(dict(data))
        except EtzdError as exc:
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

    def to_toml(self, path: str | os.PathLike) -> Path:
        """Write this platform as TOML (explicit joints; reads back identical with :meth:`from_toml`).

        Parameters
        ----------
        path : path-like
            The file to write (atomically).

        Returns
        -------
        Path
            The file written.
        """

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
        """Leg vectors ``l_i = c + T b'_i - a_i`` (eq. 6); see :func:`etzd.kinematics.leg_vectors`.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            ``[x, y, z, phi, theta, psi]``, m and rad, relative to home.

        Returns
        -------
        ndarray, shape (..., 6, 3)
            One vector per leg, base frame, m.
        """
        return kinematics.leg_vectors(self, pose)

    def leg_lengths(self, pose) -> np.ndarray:
        """Leg lengths ``lbar_i = |l_i|`` (eq. 6); see :func:`etzd.kinematics.leg_lengths`.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            m and rad, relative to home.

        Returns
        -------
        ndarray, shape (..., 6)
            m.
        """
        return kinematics.leg_lengths(self, pose)

    def jacobian(self, pose, kind: str = "exact") -> np.ndarray:
        """The Jacobian ``d lbar / d r`` (eq. 9); see :func:`etzd.kinematics.jacobian`.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            m and rad, relative to home.
        kind : {"exact", "paper"}
            The true derivative, or eq. (9) as printed.

        Returns
        -------
        ndarray, shape (..., 6, 6)
        """
        return kinematics.jacobian(self, pose, kind)

    def forward_kinematics(self, lengths, guess=None) -> np.ndarray:
        """The pose with the given leg lengths; see :func:`etzd.kinematics.forward_kinematics`.

        Parameters
        ----------
        lengths : array_like, shape (..., 6)
            Leg lengths, m.
        guess : array_like, shape (..., 6), optional
            Newton's starting pose; home when omitted.

        Returns
        -------
        ndarray, shape (..., 6)
            m and rad, relative to home.
        """
        return kinematics.forward_kinematics(self, lengths, guess)

    def condition_number(self, pose, kind: str = "exact"):
        """The Jacobian's 2-norm condition number; see :func:`etzd.kinematics.condition_number`.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            m and rad, relative to home.
        kind : {"exact", "paper"}
            Which Jacobian.

        Returns
        -------
        float or ndarray, shape (...)
        """
        return kinematics.condition_number(self, pose, kind)

    def check_pose(self, pose, max_condition: float | None = None) -> None:
        """Check poses against the stroke and the singularity limit; see :func:`etzd.kinematics.check_pose`.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            m and rad, relative to home.
        max_condition : float, optional
            Condition-number limit; the platform's ``max_condition`` when omitted.

        Raises
        ------
        UnreachablePoseError
            A leg outside its stroke (naming the leg and its length).
        SingularityError
            A condition number beyond the limit.
        """
        kinematics.check_pose(self, pose, max_condition)

    def check_path(
        self, poses, twists=None, times=None, *, max_condition: float | None = None, what: str = "pose"
    ) -> None:
        """Check a sampled path before a run; see :func:`etzd.kinematics.check_path`.

        Parameters
        ----------
        poses : array_like, shape (N, 6)
            Desired poses, m and rad.
        twists : array_like, shape (N, 6), optional
            Their rates; with them the feed-forward leg speeds ``A r_d_dot`` are checked too.
        times : array_like, shape (N,), optional
            Sample times, s, named in the errors.
        max_condition : float, optional
            Condition-number limit; the platform's when omitted.
        what : str
            What the poses are, named in the errors.

        Raises
        ------
        UnreachablePoseError, SingularityError, LegSpeedError
            Naming the time and the leg.
        """
        kinematics.check_path(self, poses, twists, times, max_condition=max_condition, what=what)

    def leg_clearance(self, pose):
        """The smallest distance between two leg segments; see :func:`etzd.kinematics.leg_clearance`.

        Parameters
        ----------
        pose : array_like, shape (..., 6)
            m and rad, relative to home.

        Returns
        -------
        float or ndarray, shape (...)
            m.
        """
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
        """A human-readable summary: joints, stroke, home leg lengths, conditioning.

        Returns
        -------
        str
            Several lines, one per leg after a header (``etzd describe`` prints it).
        """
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
