"""The Stewart platform class: an immutable 6-6 hexapod, its constructors and its kinematic methods.

Frames (paper Appendix): {O1} fixed to the base with its origin at the base
centre; {O2} fixed to the mobile platform with its origin at the platform
centre, which sits at ``c_home = [0, 0, home_height]`` in the home pose.
Leg ``i`` joins base joint ``a_i`` (in {O1}) to platform joint ``b'_i`` (in {O2}).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import kinematics
from . import _files
from ._fields import check_home, checked_fields, model_vector
from ._symmetric import _DEFAULTS, symmetric_layout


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
        for attr, value in checked_fields(self).items():
            object.__setattr__(self, attr, value)
        object.__setattr__(self, "model", model_vector(self))
        check_home(self)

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
        a, b, home_height, lo, hi = symmetric_layout(
            base_radius, platform_radius, base_half_angle_deg, platform_half_angle_deg, home_height, stroke
        )
        options.setdefault("name", "symmetric")
        return cls(a, b, home_height, lo, hi, max_leg_speed=max_leg_speed, **options)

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
        return _files.read_toml(cls, path)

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
        return _files.from_dict(cls, data, source)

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
        return _files.write_toml(self, path)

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
