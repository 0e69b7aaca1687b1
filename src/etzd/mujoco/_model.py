"""MJCF text of a 6-UPS hexapod built from a :class:`~etzd.geometry.StewartPlatform`.

Topology (docs/design.md, "Plants", ``"mujoco"``): the platform is a free body with six
anchor sites at ``b'_i``; leg ``i`` is a cylinder body at ``a_i`` on two hinges (a
universal joint) whose local ``z`` axis points at its platform anchor in the home pose,
with a rod child body on a ``slide`` joint along ``z``. The rod tip site sits at
``z = home_length_i`` and is tied to the platform anchor by an equality ``connect``, so
slide position 0 is the home leg length: ``lbar_i = home_length_i + qpos(slide_i)``.
Everything is written in the assembled home pose, so the constraints hold at ``qpos0``.
Each slide carries a ``velocity`` actuator (``u`` in m/s, gain ``kv`` in N s/m).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import defaults
from ..errors import EtzdError

if TYPE_CHECKING:
    from ..geometry import StewartPlatform

__all__ = ["model_xml", "DEFAULTS"]

# Settings that keep the model stable with implicitfast at a 0.5 ms step (benchmarks/bench_mujoco.py).
DEFAULTS = dict(
    payload_mass=2.0,
    gain=2e4,
    armature=10.0,
    timestep=defaults.TAU,
    substeps=1,
    solref=(0.001, 1.0),
    solimp=(0.999, 0.9999, 0.001),
    cylinder_mass=0.5,
    rod_mass=0.2,
    leg_radius=0.02,
)


def _fmt(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.atleast_1d(values))


def _quat_z_to(direction: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of the shortest rotation taking ``e_z`` to ``direction``."""
    d = direction / np.linalg.norm(direction)
    axis = np.cross([0.0, 0.0, 1.0], d)
    s, c = np.linalg.norm(axis), d[2]
    if s < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0]) if c > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    half = 0.5 * math.atan2(s, c)
    return np.concatenate([[math.cos(half)], math.sin(half) * axis / s])


def leg_frames(platform: StewartPlatform) -> tuple[np.ndarray, np.ndarray]:
    """Home leg directions ``(6, 3)`` (unit, base frame) and the leg-body quaternions ``(6, 4)``."""
    legs = platform.leg_vectors(np.zeros(6))
    dirs = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    return dirs, np.array([_quat_z_to(d) for d in dirs])


def _payload_inertia(platform: StewartPlatform, mass: float, inertia) -> str:
    if inertia is None:  # a uniform disc through the platform joints
        r = float(np.max(np.linalg.norm(platform.platform_joints[:, :2], axis=1)))
        return f'diaginertia="{_fmt([mass * r * r / 4, mass * r * r / 4, mass * r * r / 2])}"'
    arr = np.asarray(inertia, dtype=float)
    if arr.shape == (3,) and np.all(arr > 0):
        return f'diaginertia="{_fmt(arr)}"'
    if arr.shape == (3, 3) and np.allclose(arr, arr.T) and np.all(np.linalg.eigvalsh(arr) > 0):
        return f'fullinertia="{_fmt(arr[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]])}"'
    raise EtzdError(
        f"payload_inertia: expected 3 positive numbers or a symmetric positive 3x3 (kg m^2), got {inertia!r}"
    )


def _check_positive(**values) -> None:
    for name, value in values.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) or value <= 0:
            raise EtzdError(f"{name}: expected a positive finite number, got {value!r}")


def _leg_xml(platform: StewartPlatform, i: int, quat: np.ndarray, home: float, opts: dict) -> str:
    lo, hi = platform.min_leg_length[i] - home, platform.max_leg_length[i] - home
    rad, body_len = opts["leg_radius"], 0.5 * home
    contact = 'contype="1" conaffinity="1"' if opts["leg_contacts"] else 'contype="0" conaffinity="0"'
    force = ""
    if opts["force_range"] is not None:
        force = f' forcelimited="true" forcerange="{_fmt([-opts["force_range"], opts["force_range"]])}"'
    return (
        f"""
    <body name="leg{i}" pos="{_fmt(platform.base_joints[i])}" quat="{_fmt(quat)}">
      <joint name="leg{i}_u1" type="hinge" axis="1 0 0"/>
      <joint name="leg{i}_u2" type="hinge" axis="0 1 0"/>
      <geom name="cylinder{i}" type="cylinder" fromto="0 0 0 0 0 {body_len:.17g}" size="{1.5 * rad:.17g}"
            mass="{opts["cylinder_mass"]:.17g}" rgba="0.35 0.45 0.6 1" {contact}/>
      <body name="rod{i}">
        <joint name="slide{i}" type="slide" axis="0 0 1" range="{lo:.17g} {hi:.17g}"
               armature="{opts["armature"]:.17g}"/>
        <geom name="rod{i}" type="cylinder" fromto="0 0 {0.3 * home:.17g} 0 0 {home:.17g}" size="{rad:.17g}"
              mass="{opts["rod_mass"]:.17g}" rgba="0.8 0.8 0.8 1" {contact}/>
        <site name="tip{i}" pos="0 0 {home:.17g}" size="{rad:.17g}"/>
      </body>
    </body>""",
        (
            f'    <velocity name="servo{i}" joint="slide{i}" kv="{opts["gain"]:.17g}" ctrllimited="true" '
            f'ctrlrange="{_fmt([-platform.max_leg_speed, platform.max_leg_speed])}"{force}/>'
        ),
    )


def model_xml(
    platform: StewartPlatform,
    payload_mass: float = DEFAULTS["payload_mass"],
    payload_inertia=None,
    gain: float = DEFAULTS["gain"],
    armature: float = DEFAULTS["armature"],
    force_range: float | None = None,
    gravity: bool = True,
    leg_contacts: bool = False,
    substeps: int = DEFAULTS["substeps"],
    timestep: float = DEFAULTS["timestep"],
    solref=DEFAULTS["solref"],
    solimp=DEFAULTS["solimp"],
    cylinder_mass: float = DEFAULTS["cylinder_mass"],
    rod_mass: float = DEFAULTS["rod_mass"],
    leg_radius: float = DEFAULTS["leg_radius"],
) -> str:
    """MJCF text of the hexapod in its home pose.

    Parameters
    ----------
    platform : StewartPlatform
        Joints ``a_i``, ``b'_i``, home height, stroke and leg speed limit.
    payload_mass : float
        Mass of the moving platform with its payload, kg.
    payload_inertia : None, array_like (3,) or (3, 3)
        Its inertia about the platform centre in {O2}, kg m^2; default a uniform disc
        through the platform joints.
    gain : float
        Velocity-servo gain ``kv`` of every leg, N s/m: force ``kv (u - lbar_dot)``.
    armature : float
        Slide armature (reflected actuator inertia), kg; what keeps a stiff servo
        stable with ``implicitfast``.
    force_range : float or None
        Leg force limit ``|F| <= force_range``, N; None for unlimited.
    gravity : bool
        Gravity ``-9.81 e_z`` on or off.
    leg_contacts : bool
        Leg-leg contacts on (the platform and base never collide); off by default.
    substeps : int
        MuJoCo steps per control period.
    timestep : float
        Control period ``tau``, s; the MuJoCo step is ``timestep / substeps``.
    solref, solimp : sequence of float
        Parameters of the six ``connect`` constraints.
    cylinder_mass, rod_mass, leg_radius : float
        Leg bodies: masses (kg) and rod radius (m; the cylinder is 1.5 times wider).

    Returns
    -------
    str
        MJCF text; load it with ``mujoco.MjModel.from_xml_string``.
    """
    _check_positive(
        payload_mass=payload_mass,
        gain=gain,
        timestep=timestep,
        cylinder_mass=cylinder_mass,
        rod_mass=rod_mass,
        leg_radius=leg_radius,
    )
    if not isinstance(armature, (int, float)) or not math.isfinite(armature) or armature < 0:
        raise EtzdError(f"armature: expected a finite number >= 0 (kg), got {armature!r}")
    if force_range is not None:
        _check_positive(force_range=force_range)
    if not isinstance(substeps, int) or isinstance(substeps, bool) or substeps < 1:
        raise EtzdError(f"substeps: expected a positive integer, got {substeps!r}")
    opts = dict(
        gain=gain,
        armature=armature,
        force_range=force_range,
        leg_contacts=leg_contacts,
        cylinder_mass=cylinder_mass,
        rod_mass=rod_mass,
        leg_radius=leg_radius,
    )
    _, quats = leg_frames(platform)
    home = platform.home_leg_lengths
    legs = [_leg_xml(platform, i, quats[i], home[i], opts) for i in range(6)]
    inertia = _payload_inertia(platform, payload_mass, payload_inertia)
    disc = float(np.max(np.linalg.norm(platform.platform_joints[:, :2], axis=1)))
    base = float(np.max(np.linalg.norm(platform.base_joints[:, :2], axis=1)))
    anchors = "\n".join(
        f'      <site name="anchor{i}" pos="{_fmt(platform.platform_joints[i])}" size="{leg_radius:.17g}"/>'
        for i in range(6)
    )
    soft = f'solref="{_fmt(solref)}" solimp="{_fmt(solimp)}"'
    connects = "\n".join(f'    <connect name="ball{i}" site1="tip{i}" site2="anchor{i}" {soft}/>' for i in range(6))
    flag = "" if leg_contacts else '\n    <flag contact="disable"/>'
    g = -9.81 if gravity else 0.0
    xml = f"""<mujoco model="etzd_hexapod">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep / substeps:.17g}" integrator="implicitfast" gravity="0 0 {g}">{flag}
  </option>
  <worldbody>
    <geom name="base" type="cylinder" size="{base:.17g} 0.005" pos="0 0 -0.005" rgba="0.5 0.5 0.5 1"
          contype="0" conaffinity="0"/>
    <body name="platform" pos="0 0 {platform.home_height:.17g}">
      <freejoint name="platform"/>
      <inertial pos="0 0 0" mass="{payload_mass:.17g}" {inertia}/>
      <geom name="platform" type="cylinder" size="{disc:.17g} 0.005" rgba="0.9 0.6 0.1 1" mass="0"
            contype="0" conaffinity="0"/>
{anchors}
    </body>{"".join(leg for leg, _ in legs)}
  </worldbody>
  <equality>
{connects}
  </equality>
  <actuator>
{chr(10).join(act for _, act in legs)}
  </actuator>
</mujoco>
"""
    _check_loads(xml)
    return xml


def _check_loads(xml: str) -> None:
    """Raise a one-line :class:`EtzdError` if MuJoCo (when installed) refuses to compile ``xml``: every
    value passed the checks above, but MuJoCo has bounds of its own (a mass or an inertia below its
    ``mjMINVAL``, say), and a model it cannot load must never be written."""
    try:
        import mujoco
    except ImportError:
        return
    try:
        mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        reason = " ".join(str(exc).split())[:300]
        raise EtzdError(f"MuJoCo refuses the model these settings make: {reason}") from None
