"""A MuJoCo hexapod driven one control period at a time: the ``"mujoco"`` plant's state.

Measurements are read from the state *after* the last ``mj_step`` (``qpos``, ``qvel``),
which are the values at ``t_(k+1)``; no derived quantity (``xpos``, ...) is used for
them, so nothing is one step stale and no extra ``mj_forward`` is needed.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from .._core import layout as L
from ..errors import EtzdError, SimulationError
from ..kinematics import rotation_matrix
from ._kernels import free_joint_pose_into, max_gap, output_into, state_status
from ._model import DEFAULTS, leg_frames, model_xml
from ._status import STATUS_BAD_ACCELERATION, STATUS_BAD_STATE, STATUS_CONSTRAINT

if TYPE_CHECKING:
    from ..geometry import StewartPlatform

__all__ = [
    "HexapodSim",
    "STATUS_OK",
    "STATUS_BAD_ACCELERATION",
    "STATUS_BAD_STATE",
    "STATUS_NONFINITE",
    "STATUS_CONSTRAINT",
    "STATUS_MESSAGES",
    "OUTPUT_SIZE",
    "pose_from_free_joint",
]

# The loop's own codes, and the engine's failures registered with it (``_status``), so that a status
# passes through the plant unchanged.
STATUS_OK = L.STATUS_OK
STATUS_NONFINITE = L.STATUS_NONFINITE
STATUS_MESSAGES = {
    code: L.STATUS_MESSAGES[code]
    for code in (STATUS_NONFINITE, STATUS_BAD_ACCELERATION, STATUS_BAD_STATE, STATUS_CONSTRAINT)
}
OUTPUT_SIZE = L.OUT_SIZE  # pose (6), twist (6), leg lengths (6): layout.OUT_*
RESET_TOLERANCE = 1e-6  # m, tip-anchor distance accepted after reset
SEPARATION_LIMIT = 1e-3  # m, tip-anchor distance that means the mechanism came apart

_W = mujoco.mjtWarning
_WARN_QACC = int(_W.mjWARN_BADQACC)
_WARN_STATE = (int(_W.mjWARN_BADQPOS), int(_W.mjWARN_BADQVEL))
_WARN_CTRL = int(_W.mjWARN_BADCTRL)


def _quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / math.sqrt(q @ q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _matrix_to_quat(T: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(T).ravel())
    return quat


def pose_from_free_joint(qpos: np.ndarray, qvel: np.ndarray, home_height: float, out: np.ndarray) -> None:
    """Pose and pose rate from a free joint's ``qpos`` (7,) and ``qvel`` (6,).

    Writes ``out[:6]`` the pose ``[x, y, z, phi, theta, psi]`` relative to home (``T =
    Rz(psi) Ry(theta) Rx(phi)``: ``phi = atan2(T21, T22)``, ``theta = -asin(T20)``,
    ``psi = atan2(T10, T00)``) and ``out[6:12]`` its time derivative. MuJoCo's free-joint
    ``qvel`` is the linear velocity of the body origin in the world frame and the angular
    velocity in the body frame; the Euler rates solve ``T omega_body = E(q) q_dot``.

    Parameters
    ----------
    qpos : ndarray, shape (7,)
        The free joint's position and quaternion.
    qvel : ndarray, shape (6,)
        Its linear (world frame) and angular (body frame) velocity.
    home_height : float
        The platform centre's height at home, m.
    out : ndarray, shape (12,)
        Written: the pose and its rate.
    """
    free_joint_pose_into(np.ascontiguousarray(qpos, float), np.ascontiguousarray(qvel, float), home_height, out)


class HexapodSim:
    """The hexapod of :func:`etzd.mujoco.model_xml` as a MuJoCo model and its state.

    Parameters
    ----------
    platform : StewartPlatform
    tau : float
        Control period, s; each :meth:`step` runs ``substeps`` MuJoCo steps of ``tau / substeps``.
    substeps : int
        MuJoCo steps per control period.
    hold_gravity : bool
        The drives hold the static leg forces of the start pose (:meth:`static_leg_forces`) as a
        constant force on each slide, beside the velocity servo: the mechanism starts in static
        equilibrium under gravity (a velocity servo alone holds a load only while its leg sinks at
        ``F / kv``).  Off by default.
    **options
        Passed to :func:`~etzd.mujoco.model_xml` (``payload_mass``, ``gain``, ``armature``,
        ``force_range``, ``gravity``, ``leg_contacts``, ``solref``, ``solimp``, ...).

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    xml : str
        The MJCF text the model was compiled from.
    home_lengths : ndarray (6,)
        Leg lengths at slide position 0, m.
    status : int
        :data:`STATUS_OK`, or the code of the first failure since the last :meth:`reset`.
    """

    def __init__(
        self,
        platform: StewartPlatform,
        tau: float = DEFAULTS["timestep"],
        substeps: int = 1,
        hold_gravity: bool = False,
        **options,
    ):
        if not isinstance(hold_gravity, bool):
            raise EtzdError(f"hold_gravity: expected True or False, got {hold_gravity!r}")
        self.hold_gravity = hold_gravity
        self.platform = platform
        self.xml = model_xml(platform, timestep=tau, substeps=substeps, **options)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        self.tau, self.substeps = float(tau), substeps
        self.home_lengths = platform.home_leg_lengths
        self._height = float(platform.home_height)
        _, quats = leg_frames(platform)
        self._leg_rot = np.array([_quat_to_matrix(q) for q in quats])
        jnt = self.model.joint
        self._slide_q = np.array([jnt(f"slide{i}").qposadr[0] for i in range(6)])
        self._slide_v = np.array([jnt(f"slide{i}").dofadr[0] for i in range(6)])
        self._hinge_q = np.array([[jnt(f"leg{i}_u{j}").qposadr[0] for j in (1, 2)] for i in range(6)])
        free = jnt("platform")
        self._free_q, self._free_v = int(free.qposadr[0]), int(free.dofadr[0])
        tips = [self.model.site(f"tip{i}").id for i in range(6)]
        anchors = [self.model.site(f"anchor{i}").id for i in range(6)]
        self._tips, self._anchors = np.array(tips, dtype=np.int64), np.array(anchors, dtype=np.int64)
        # the kernels' indices as float64, the type the compiled plant passes them in: one compiled version each
        self._kernel_sites = (self._tips.astype(float), self._anchors.astype(float))
        self._kernel_slide_q = self._slide_q.astype(float)
        self._warnings = self.data.warning.number  # a live view
        self.reset()

    # ------------------------------------------------------------------ state

    def reset(self, pose0=None) -> None:
        """Assemble the mechanism at rest at a pose.

        The free joint gets ``c`` and the quaternion of ``T``, each slide
        ``leg_lengths(pose0) - home_length`` and each universal joint the two
        angles that point its leg at the platform anchor (solved in closed form).

        Parameters
        ----------
        pose0 : array_like, shape (6,), optional
            m and rad, relative to home; home when omitted.

        Raises
        ------
        EtzdError
            ``pose0`` is malformed or outside the workspace (stroke, conditioning).
        SimulationError
            The assembled constraints are violated by more than 1e-6 m.
        """
        pose = np.zeros(6) if pose0 is None else np.asarray(pose0, dtype=float)
        if pose.shape != (6,):
            raise EtzdError(f"pose0: expected shape (6,), got {pose.shape}")
        self.platform.check_pose(pose)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.status = STATUS_OK
        T = rotation_matrix(pose[3:])
        q = self._free_q
        d.qpos[q : q + 3] = pose[:3] + [0.0, 0.0, self.platform.home_height]
        d.qpos[q + 3 : q + 7] = _matrix_to_quat(T)
        legs = self.platform.leg_vectors(pose)
        lengths = np.linalg.norm(legs, axis=1)
        d.qpos[self._slide_q] = lengths - self.home_lengths
        # Leg body rotation R0 Rx(q1) Ry(q2) takes e_z to the leg direction d: R0^T d = [s2, -s1 c2, c1 c2].
        local = np.einsum("ikj,ik->ij", self._leg_rot, legs) / lengths[:, None]
        d.qpos[self._hinge_q[:, 0]] = np.arctan2(-local[:, 1], local[:, 2])
        d.qpos[self._hinge_q[:, 1]] = np.arcsin(np.clip(local[:, 0], -1.0, 1.0))
        mujoco.mj_forward(m, d)
        gap = self.constraint_violation()
        if not gap <= RESET_TOLERANCE:
            raise SimulationError(f"reset: the assembled legs miss their anchors by {gap:.3g} m (> 1e-6 m)")
        if self.hold_gravity:
            d.qfrc_applied[self._slide_v] = self.static_leg_forces()

    def static_leg_forces(self) -> np.ndarray:
        """Slide forces (6,), N, that hold the mechanism at rest in its current pose under gravity.

        Static equilibrium of the closed chain at ``qvel = 0``: ``B F + J_c^T f_c = qfrc_bias``
        (gravity), ``B`` the slide columns, ``J_c`` (18 x nv) the tip-anchor constraints' Jacobian
        (``jac(tip) - jac(anchor)`` per leg) and ``f_c`` their forces; solved by least squares.
        Call after :meth:`reset` (the state at rest).

        Returns
        -------
        ndarray, shape (6,)
            The slide forces, N.
        """
        m, d = self.model, self.data
        nv = m.nv
        rows = []
        jac_tip, jac_anchor = np.zeros((3, nv)), np.zeros((3, nv))
        for tip, anchor in zip(self._tips, self._anchors, strict=True):
            mujoco.mj_jacSite(m, d, jac_tip, None, int(tip))
            mujoco.mj_jacSite(m, d, jac_anchor, None, int(anchor))
            rows.append(jac_tip - jac_anchor)
        B = np.zeros((nv, 6))
        B[self._slide_v, np.arange(6)] = 1.0
        system = np.hstack([B, np.vstack(rows).T])
        solution = np.linalg.lstsq(system, d.qfrc_bias.copy(), rcond=None)[0]
        return solution[:6]

    def constraint_violation(self) -> float:
        """Largest tip-anchor distance, m, at the positions of the last kinematics pass.

        After :meth:`reset` that is the current state; after :meth:`step` it is the start
        of the last MuJoCo step (``mj_step`` computes kinematics before integrating).

        Returns
        -------
        float
            m.
        """
        return max_gap(self.data.site_xpos, *self._kernel_sites)

    # ------------------------------------------------------------------ one period

    def step(self, u, tau: float | None = None) -> int:
        """Hold the leg velocities ``u`` (6,), m/s, over one control period.

        ``u`` goes to ``data.ctrl`` (MuJoCo clips it to ``+-max_leg_speed``); ``tau``
        (s) changes the period if given. Returns :data:`STATUS_OK` or a nonzero code
        of :data:`STATUS_MESSAGES`: MuJoCo resets the state after a bad acceleration and
        only counts a warning, so the warning counters, the finiteness of ``qpos`` and
        the tip-anchor gap are checked after every period. A failure is sticky: later
        calls return the same code without stepping until :meth:`reset`.

        Parameters
        ----------
        u : array_like, shape (6,)
            Leg velocities, m/s.
        tau : float, optional
            A new control period, s.

        Returns
        -------
        int
            :data:`STATUS_OK` or a code of :data:`STATUS_MESSAGES`.
        """
        if self.status != STATUS_OK:
            return self.status
        m, d = self.model, self.data
        if tau is not None:
            self.set_period(tau)
        d.ctrl[:] = u
        for _ in range(self.substeps):
            mujoco.mj_step(m, d)
        warn = self._warnings  # counters since reset; the first failure is sticky, so any count is new
        if warn[_WARN_QACC]:
            self.status = STATUS_BAD_ACCELERATION
        elif warn[_WARN_STATE[0]] or warn[_WARN_STATE[1]]:
            self.status = STATUS_BAD_STATE
        elif warn[_WARN_CTRL]:
            self.status = STATUS_NONFINITE
        else:
            self.status = state_status(d.qpos, d.site_xpos, *self._kernel_sites, SEPARATION_LIMIT)
        return self.status

    def set_period(self, tau: float) -> None:
        """Change the control period to ``tau`` s (the MuJoCo step becomes ``tau / substeps``).

        Parameters
        ----------
        tau : float
            s.
        """
        if tau != self.tau:
            self.tau = float(tau)
            self.model.opt.timestep = self.tau / self.substeps

    def output(self, out: np.ndarray | None = None) -> np.ndarray:
        """Pose (6), twist (6) and leg lengths (6) of the current state into ``out`` (18,).

        Pose relative to home (m, rad), twist its time derivative (m/s and Euler-angle
        rates, rad/s), leg lengths ``home_length + qpos(slide)`` (m); all from ``qpos``
        and ``qvel`` after the last step, i.e. at ``t_(k+1)``.

        Parameters
        ----------
        out : ndarray, shape (18,), optional
            Written in place; a new array when omitted.

        Returns
        -------
        ndarray, shape (18,)
            ``out``.
        """
        if out is None:
            out = np.empty(OUTPUT_SIZE)
        d = self.data
        slide_q = self._kernel_slide_q
        output_into(d.qpos, d.qvel, self._free_q, self._free_v, slide_q, self.home_lengths, self._height, out)
        return out

    @property
    def leg_velocities(self) -> np.ndarray:
        """Slide velocities ``lbar_dot`` (6,), m/s."""
        return self.data.qvel[self._slide_v].copy()

    @property
    def time(self) -> float:
        """Simulated time since the last :meth:`reset`, s."""
        return float(self.data.time)
