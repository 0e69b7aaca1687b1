"""One continuous-time run's pieces (:func:`etzd.simulate_continuous`): the compiled kernels'
arguments and callbacks, scipy's integration by segments between events, and the result's rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._core import ivp as kernels
from ._core import layout as L
from ._core.jit import ensure_compiled
from ._core.loop import fires
from .controllers import Controller
from .errors import SimulationError
from .geometry import StewartPlatform
from .results import SimulationResult


class _Stop(Exception):
    """A kernel or the integrator failed at time ``t``: ``why`` is the one-line reason."""

    def __init__(self, why: str, t: float):
        super().__init__(why)
        self.why = why
        self.t = t


class _Event:
    """The trigger as solve_ivp's event function: terminal, on an upward zero crossing of ``J``."""

    terminal = True
    direction = 1.0

    def __init__(self, system: _System):
        self.system = system

    def __call__(self, t: float, y: np.ndarray) -> float:
        return self.system.trigger(t, y)


@dataclass
class _System:
    """The compiled kernels' arguments (``ctx``, the path's grid, scratch) and the callbacks."""

    ctx: np.ndarray
    grid: np.ndarray
    kernel: object  # the trigger's compiled kernel
    rule: tuple  # its memory: (params, state, sig)
    work: np.ndarray = field(default_factory=lambda: np.zeros((6, 6, 6)))
    value: object = field(init=False, repr=False)  # the typed event function, compiled once a run

    def __post_init__(self) -> None:
        self.value = ensure_compiled(kernels.trigger_value)

    def _check(self, t: float) -> None:
        code = int(self.ctx[L.CT_STATUS])
        if code != L.STATUS_OK:
            raise _Stop(L.STATUS_MESSAGES[code], t)

    def rate(self, t: float, y: np.ndarray) -> np.ndarray:
        f = kernels.rhs(t, y, self.ctx, self.grid, self.work)
        if self.ctx[L.CT_STATUS] != 0.0:
            self._check(t)
        return f

    def trigger(self, t: float, y: np.ndarray) -> float:
        y = np.ascontiguousarray(y, dtype=float)
        J = self.value(t, y, self.ctx, self.grid, self.work, self.kernel, self.rule)
        if self.ctx[L.CT_STATUS] != 0.0:
            self._check(t)
        return J

    def command(self, t: float, y: np.ndarray) -> None:
        kernels.command_into(t, y, self.ctx, self.grid, self.work)
        self._check(t)

    @property
    def u(self) -> np.ndarray:
        return self.ctx[L.CT_U : L.CT_U + 6]


@dataclass
class _Record:
    """What the run keeps per sample: the state, the input before and after ``t_k``'s decision."""

    times: np.ndarray
    states: np.ndarray = field(init=False)
    u_before: np.ndarray = field(init=False)
    u_after: np.ndarray = field(init=False)
    rows: int = 0
    event_times: list = field(default_factory=list)  # when u was recomputed (continuous ZD: none kept)
    events: int = 0  # how many times u was recomputed

    def __post_init__(self) -> None:
        n = self.times.size
        self.states, self.u_before, self.u_after = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))

    def add(self, y: np.ndarray, before: np.ndarray, after: np.ndarray) -> None:
        k = self.rows
        self.states[k], self.u_before[k], self.u_after[k] = y, before, after
        self.rows = k + 1

    def add_many(self, ys: np.ndarray, u: np.ndarray) -> None:
        k, m = self.rows, ys.shape[1]
        self.states[k : k + m] = ys.T
        self.u_before[k : k + m] = u
        self.u_after[k : k + m] = u
        self.rows = k + m


def _solve(system: _System, t0: float, t1: float, y0: np.ndarray, opts: dict, t_eval=None, event=None):
    """One ``solve_ivp`` call (RK45); a failed integration raises :class:`_Stop`."""
    from scipy.integrate import solve_ivp  # here, not at import: a sampled run does without its 0.3 s

    sol = solve_ivp(system.rate, (t0, t1), y0, method="RK45", t_eval=t_eval, events=event, **opts)
    if sol.status < 0:
        raise _Stop(f"the integrator failed ({sol.message})", float(sol.t[-1]) if sol.t.size else t0)
    return sol


def _run_events(
    system: _System, y0: np.ndarray, record: _Record, opts: dict, min_dwell: float, max_events: int
) -> None:
    """ETZD with the trigger as an event function of continuous time (the module's Zeno guard).

    Each segment starts at an update or at a sample: armed (a terminal event on ``J`` crossing
    zero upward) when ``J < 0`` there and no dwell is pending, else disarmed up to the dwell's end
    (or, with no dwell, the next sample), where ``J > 0`` is an update.
    """
    times = record.times
    n, t_last = times.size, times[-1]
    event = _Event(system)
    t, y, k, update = 0.0, y0, 0, True
    while True:
        before = system.u.copy()
        if update:
            system.command(t, y)
            record.event_times.append(t)
            if len(record.event_times) > max_events * (k + 1):
                raise _Stop(f"more than {max_events} events per period (Zeno behaviour)", t)
        if k < n and times[k] == t:  # a sample at the segment's start: its state is exact
            record.add(y, before, system.u)
            k += 1
        if t >= t_last:
            return
        until = t + min_dwell if update else t
        armed = until <= t and system.trigger(t, y) < 0.0
        stop = t_last if armed else min(until if until > t else times[k], t_last)
        t_eval = times[k : np.searchsorted(times, stop, side="right")]
        if not (t_eval.size and t_eval[-1] == stop):
            t_eval = np.append(t_eval, stop)  # the segment's end state
        sol = _solve(system, t, stop, y, opts, t_eval, [event] if armed else None)
        fired = sol.status == 1
        t_end = float(sol.t_events[0][-1]) if fired else stop
        ts, ys = np.asarray(sol.t), np.asarray(sol.y).reshape(6, -1)  # solve_ivp gives lists for no t_eval point
        inside = np.count_nonzero(ts < t_end)
        record.add_many(ys[:, :inside], system.u)
        k += inside
        y = sol.y_events[0][-1] if fired else ys[:, -1]
        update = fired or (not armed and system.trigger(t_end, y) > 0.0)
        t = t_end


def _run_law(system: _System, y0: np.ndarray, record: _Record, opts: dict) -> None:
    """Continuous ZD: the law inside the right-hand side; every evaluation is a recomputation."""
    times = record.times
    system.ctx[L.CT_LAW] = 1.0
    sol = _solve(system, 0.0, float(times[-1]), y0, opts, times) if times.size > 1 else None
    states = y0[:, None] if sol is None else sol.y
    system.ctx[L.CT_LAW] = 0.0
    for k in range(times.size):
        system.command(times[k], states[:, k])
        record.add(states[:, k], system.u, system.u)
    record.events = 1 if sol is None else sol.nfev


def _run_samples(system: _System, y0: np.ndarray, record: _Record, opts: dict, tau: float, trigger) -> None:
    """The sampled loop's decisions (docs/design.md steps 1-3), each period by one ``solve_ivp`` call.

    ``trigger``: the controller's, for its ``min_interval`` and ``max_interval``; its kernel is
    ``system.rule``'s.
    """
    times = record.times
    y, since = y0, 0
    for k in range(times.size):
        t = times[k]
        before = system.u.copy()
        J = system.trigger(t, y)
        fire = fires.py_func(k, J, since, trigger.min_interval, trigger.max_interval)
        if fire:
            system.command(t, y)
            record.event_times.append(t)
        since = 1 if fire else since + 1
        record.add(y, before, system.u)
        if k + 1 < times.size:
            y = _solve(system, k * tau, k * tau + tau, y, opts).y[:, -1]


def _context(platform: StewartPlatform, plant: int, kind: int, controller: Controller, pose0: np.ndarray, tau: float):
    ctx = np.zeros(L.CT_SIZE)
    ctx[: L.MODEL_SIZE] = platform.model
    ctx[L.CT_PLANT] = plant
    ctx[L.CT_KIND] = kind
    ctx[L.CT_TWIST_KIND] = kind if plant == L.CT_PLANT_POSE else L.KIND_EXACT
    ctx[L.CT_LAMBDA] = controller.lam
    ctx[L.CT_TAU] = tau
    ctx[L.CT_GUESS : L.CT_GUESS + 6] = pose0
    return ctx


def _rows(system: _System, record: _Record, pose0: np.ndarray):
    """Pose, leg lengths and ``J`` of the recorded rows; a :class:`_Stop` for the first bad one, or None."""
    m = record.rows
    poses, lengths, J = np.zeros((m, 6)), np.zeros((m, 6)), np.zeros(m)
    system.ctx[L.CT_GUESS : L.CT_GUESS + 6] = pose0  # forward kinematics warm-started row to row
    rows_into = ensure_compiled(kernels.rows_into)
    done = rows_into(record.times[:m], record.states[:m], record.u_before[:m], system.ctx, system.grid,
                     system.work, poses, lengths, J, system.kernel, system.rule)  # fmt: skip
    failure = None if done == m else _Stop(L.STATUS_MESSAGES[int(system.ctx[L.CT_STATUS])], record.times[done])
    return poses[:done], lengths[:done], J[:done], failure


def _stroke(platform: StewartPlatform, times: np.ndarray, lengths: np.ndarray):
    """The first row whose leg lengths leave the stroke, and a :class:`_Stop` for it (or ``(rows, None)``)."""
    low, high = platform.min_leg_length, platform.max_leg_length
    out = (lengths < low) | (lengths > high)
    if not out.any():
        return lengths.shape[0], None
    k, i = np.argwhere(out)[0]
    why = f"leg {i + 1} reaches {lengths[k, i]:.6f} m, stroke [{low[i]:.6f}, {high[i]:.6f}] m"
    return int(k), _Stop(why, float(times[k]))


def _result(platform, system, record, pose_d, twist_d, params, failure) -> SimulationResult:
    """The run's :class:`SimulationResult`; a :class:`SimulationError` (with the rows before it) on a failure."""
    poses, lengths, J, bad = _rows(system, record, np.asarray(params["initial_pose"]))
    rows, out_of_stroke = _stroke(platform, record.times, lengths)
    failure = min((f for f in (failure, bad, out_of_stroke) if f is not None), key=lambda f: f.t, default=None)
    rows = min(rows, poses.shape[0], record.rows)
    updated = np.zeros(rows, dtype=bool)
    if record.event_times:
        at = np.searchsorted(record.times, np.asarray(record.event_times), side="right") - 1
        updated[at[at < rows]] = True
    else:
        updated[:] = True
    tau = params["tau"]
    result = SimulationResult(
        t=record.times[:rows],
        pose_desired=pose_d[:rows],
        twist_desired=twist_d[:rows],
        pose_actual=poses[:rows],
        pose_measured=poses[:rows],
        u=record.u_after[:rows],
        updated=updated,
        J=J[:rows],
        leg_lengths=lengths[:rows],
        tau=tau,
        params=params,
    )
    result.platform = platform
    result.event_times = np.asarray(record.event_times) if record.event_times else None
    if failure is not None:
        raise SimulationError(
            f"continuous simulation stopped at t = {failure.t:.6g} s: {failure.why}; {rows} samples kept in exc.result",
            result=result,
            step=rows,
        )
    return result
