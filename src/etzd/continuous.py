"""Continuous-time simulation: the plant by scipy's RK45, the controller's trigger as an event function.

The sampled loop (:func:`etzd.simulate`) evaluates the trigger at the samples ``t_k = k tau``.
:func:`etzd.simulate_continuous` integrates the plant by the algorithm of ``scipy.integrate.solve_ivp``
(method RK45, adaptive; by default compiled into one call a run, ``etzd._core.events``, equal to
``solve_ivp`` to rounding; ``integrator="scipy"`` calls ``solve_ivp`` itself) and recomputes the
held input ``u = A(r) (r_d_dot + lambda e)`` (eq. 2, the run's Jacobian kind) at ``t = 0`` and then

* ``check="event"``: whenever the trigger's ``J(t)`` -- its own kernel, on the signals at ``t``:
  for ETZD ``J = e.e_dot + gamma e.e / 2`` (eq. 4; ``e_dot = r_d_dot - A^-1(r) u_held``, the ideal
  twist) -- crosses zero upward, located by a terminal event function
  (direction +1; scipy brackets a sign change at the steps' ends and solves it with brentq on the
  dense output); integration restarts at each event.  For ZD: the continuous law, ``u`` recomputed
  inside the right-hand side at every ``t`` (each evaluation counts as a recomputation).
* ``check="sample"``: at the samples, exactly as the sampled loop decides (docs/design.md steps 1-3,
  ideal sensor), with ``u`` held over each period and integrated by one ``solve_ivp`` call per
  period (the slow reference of the compiled plant ``"pose-rk45"``).

Plants: ``"pose"``, the paper's model ``r_dot = A^-1(r) u`` (state r, the run's Jacobian);
``"legs"``, ``l_dot = u`` (state the leg lengths), the pose by forward kinematics (Newton, exact
Jacobian, warm-started), its twist ``A_exact^-1(r) u``.  The sensor is ideal and the hold ideal
(no speed or stroke limits; a leg leaving its stroke at a sample stops the run).

Between samples the desired path is the cubic Hermite interpolant of the task's poses and twists
on a grid of ``SUBSAMPLES`` points per period (exact at the samples; off them within
``(tau / SUBSAMPLES)^4 max|r_d''''| / 384``, 2e-17 m on the rhomboid): the task's own functions
cost 60 us a call, which the event search would pay hundreds of thousands of times.

Zeno guard.  Just after an update, ``J = (gamma / 2 - lambda) |e|^2 < 0`` on the pose plant; an
event is looked for only from a start where ``J < 0``.  When ``J >= 0`` right after an update (the
update could not make it negative: ``e = 0``, as at ``t = 0`` on the path's start, where ``J`` then
grows as ``t^3``; or ``gamma >= 2 lambda``), the event is disarmed up to the next sample, where the
trigger is evaluated as the sampled loop does (update when ``J > 0``), so such updates are at least
one period apart.  A run with more than ``MAX_EVENTS_PER_SAMPLE`` events per sample stops with a
:class:`~etzd.errors.SimulationError`.
"""

from __future__ import annotations

import numpy as np

from . import defaults
from ._continuous_run import _context, _Record, _result, _run_events, _run_law, _run_samples, _Stop, _System
from ._core import events as compiled
from ._core import layout as L
from ._core.jit import ensure_compiled
from ._setup import initial_pose_of, resolve_task, task_arrays
from ._validate import MAX_TIME, non_negative_number, positive_number
from .actuators import get_actuator
from .controllers import Controller
from .errors import EtzdError
from .geometry import StewartPlatform
from .kinematics import JACOBIAN_KINDS
from .plan import check_jacobian, check_rate, check_samples, run_params
from .plants import get_plant
from .results import SimulationResult
from .triggers import AlwaysTrigger

__all__ = [
    "simulate_continuous",
    "CHECKS",
    "CONTINUOUS_PLANTS",
    "DISCRETISATIONS",
    "SUBSAMPLES",
    "MAX_EVENTS_PER_SAMPLE",
    "INTEGRATORS",
]

#: ``check``: the trigger as an event function of continuous time, or evaluated at the samples.
CHECKS = ("event", "sample")
#: The plants the continuous simulation integrates.
CONTINUOUS_PLANTS = {"pose": L.CT_PLANT_POSE, "legs": L.CT_PLANT_LEGS}
#: Grid points per control period of the desired path's interpolant.
SUBSAMPLES = 4
#: Zeno guard: a run with more events than this per sample stops.
MAX_EVENTS_PER_SAMPLE = 64
#: ``integrator`` (``check="event"``): scipy's RK45 algorithm compiled into one call per run
#: (``etzd._core.events``, milliseconds), or ``solve_ivp`` itself (seconds; the reference).
INTEGRATORS = ("compiled", "scipy")
#: What scipy's ``solve_ivp`` says when the step size falls below ``10 ulp(t)``.
_TOO_SMALL_STEP = "Required step size is less than spacing between numbers."
#: The discretisations a :class:`etzd.RunConfig` names (``discretisation``): a description and the
#: keywords of :func:`etzd.simulate_continuous` (``min_dwell_periods`` is ``min_dwell`` in control periods).
#: ``"sampled"`` is the sampled loop, :func:`etzd.simulate`.
DISCRETISATIONS: dict[str, tuple[str, dict]] = {
    "sampled": ("the sampled-data loop (docs/design.md)", {}),
    "continuous": (
        "continuous time, the trigger an event function (solve_ivp RK45, ode45's default tolerances)",
        {"check": "event", "rtol": 1e-3, "atol": 1e-6},
    ),
    "continuous-dwell": (
        "continuous time, the trigger an event function silenced for one period after each update",
        {"check": "event", "rtol": 1e-3, "atol": 1e-6, "min_dwell_periods": 1.0},
    ),
}


def _run_compiled(system: _System, y0: np.ndarray, record: _Record, opts: dict, min_dwell: float, law: bool):
    """:func:`_run_events` (a trigger) or :func:`_run_law` (ZD) in one compiled call, scipy's algorithm."""
    tol = np.array([opts["rtol"], opts["atol"], opts["max_step"]])
    args = (system.ctx, system.grid, system.work, np.array(y0, dtype=float), record.times, tol)
    outputs = (record.states, record.u_before, record.u_after)
    if not law:
        event_times = np.empty(MAX_EVENTS_PER_SAMPLE * (record.times.size + 1) + 2)
        run_events = ensure_compiled(compiled.run_events)
        limits = (min_dwell, MAX_EVENTS_PER_SAMPLE)
        rows, events, status, t = run_events(*args, *limits, *outputs, event_times, system.kernel, system.rule)
        record.event_times = event_times[:events].tolist()
    else:
        rows, events, status, t = ensure_compiled(compiled.run_law)(*args, *outputs, system.kernel, system.rule)
        record.events = int(events)
    record.rows = int(rows)
    if status != L.STATUS_OK:
        why = {
            compiled.STATUS_STEP: f"the integrator failed ({_TOO_SMALL_STEP})",
            compiled.STATUS_ZENO: f"more than {MAX_EVENTS_PER_SAMPLE} events per period (Zeno behaviour)",
            compiled.STATUS_ROOT: "the event's root search failed (its bracket lost the sign change)",
        }.get(int(status)) or L.STATUS_MESSAGES[int(status)]
        raise _Stop(why, float(t))


def _grid(task, tau: float, n: int, pose_d: np.ndarray, twist_d: np.ndarray) -> np.ndarray:
    """The desired path at ``SUBSAMPLES`` points per period up to ``t_(N-1)`` (layout ``GRID_*``).

    Every ``SUBSAMPLES``-th row is a sample ``t_k = k tau`` with the sampled loop's very numbers.
    """
    offsets = np.arange(SUBSAMPLES) * (tau / SUBSAMPLES)
    t = (np.arange(n)[:, None] * tau + offsets[None, :]).ravel()[: (n - 1) * SUBSAMPLES + 1]
    grid = np.empty((t.size, L.GRID_SIZE))
    grid[:, L.GRID_T] = t
    on = slice(None, None, SUBSAMPLES)
    grid[on, L.GRID_POSE : L.GRID_POSE + 6] = pose_d
    grid[on, L.GRID_TWIST : L.GRID_TWIST + 6] = twist_d
    inner = np.ones(t.size, dtype=bool)
    inner[on] = False
    if inner.any():
        grid[inner, L.GRID_POSE : L.GRID_POSE + 6], grid[inner, L.GRID_TWIST : L.GRID_TWIST + 6] = task.sample(t[inner])
    return grid


def _options(rtol, atol, max_step, tau: float, check: str) -> dict:
    """solve_ivp's options, validated: ``max_step`` by default ``tau`` (events) or none (samples)."""
    rtol = positive_number("rtol", rtol, maximum=1.0)
    atol = positive_number("atol", atol, maximum=1.0)
    if max_step is None:
        max_step = tau if check == "event" else np.inf
    elif not (isinstance(max_step, (int, float, np.floating)) and max_step == np.inf):
        max_step = positive_number("max_step", max_step, maximum=MAX_TIME, unit="s")
    return {"rtol": rtol, "atol": atol, "max_step": float(max_step)}


def _checked(platform, task, controller, plant: str, jacobian: str, check: str, tau, duration):
    """Validate the arguments of :func:`etzd.simulate_continuous` (one-line :class:`EtzdError`)."""
    if not isinstance(platform, StewartPlatform):
        raise EtzdError(f"platform: expected a StewartPlatform, got {type(platform).__name__}")
    if not isinstance(controller, Controller):
        raise EtzdError(f"controller: expected an etzd controller (ZD, ETZD, ...), got {controller!r}")
    if not (controller.trigger.continuous and controller.trigger.compiled):
        raise EtzdError(
            f"controller: the continuous simulation runs a compiled trigger with a continuous form (a rule of e "
            f"and e_dot: zd, etzd, etzd-floor, threshold), not {controller.trigger.name!r}"
        )
    if check not in CHECKS:
        raise EtzdError(f"check: expected one of {list(CHECKS)}, got {check!r}")
    if not isinstance(plant, str) or plant not in CONTINUOUS_PLANTS:
        raise EtzdError(f"plant: the continuous simulation integrates {sorted(CONTINUOUS_PLANTS)}, got {plant!r}")
    check_jacobian(jacobian)
    trigger = controller.trigger
    if check == "event" and (trigger.min_interval != 1 or trigger.max_interval != 0):
        raise EtzdError("min_interval / max_interval: check='event' has no samples to count; use check='sample'")
    task = resolve_task(task)
    tau, duration, n = check_samples(task, tau, duration)
    if check == "sample":
        check_rate(tau, controller.lam)
    return task, tau, duration, n


def simulate_continuous(
    platform: StewartPlatform,
    task,
    controller: Controller,
    *,
    plant: str = "pose",
    jacobian: str = "paper",
    check: str = "event",
    rtol: float = 1e-3,
    atol: float = 1e-6,
    tau: float = defaults.TAU,
    duration: float | None = None,
    initial_pose=None,
    max_step: float | None = None,
    min_dwell: float = 0.0,
    integrator: str = "compiled",
) -> SimulationResult:
    """Simulate a controller in continuous time: the plant by ``solve_ivp`` (RK45), the trigger as an event.

    Parameters
    ----------
    platform : StewartPlatform
    task : Task or str
    controller : Controller
        Its trigger must have a continuous form (``trigger.continuous``: a compiled rule of ``e``
        and ``e_dot``, such as ZD's, ETZD's (eq. 4), the floor's and send-on-delta); its kernel is
        the event function.  ``min_interval`` / ``max_interval`` only with ``check="sample"``.
    plant : {"pose", "legs"}
        ``"pose"``: ``r_dot = A^-1(r) u`` with the run's Jacobian; ``"legs"``: ``l_dot = u``, the
        pose by forward kinematics.
    jacobian : {"paper", "exact"}
        The law's Jacobian (and the ``"pose"`` plant's).
    check : {"event", "sample"}
        ``"event"``: the trigger's ``J`` crossing zero upward is an event of continuous time (ZD:
        the continuous law); ``"sample"``: the trigger evaluated at ``t_k`` as in the sampled loop.
    rtol, atol : float
        The integrator's tolerances (> 0; ode45's defaults).  ``atol`` in m and rad (plant
        ``"pose"``) or m (``"legs"``).
    tau : float
        Control period, s: the samples at which rows are recorded (and, for ``check="sample"``,
        the trigger is evaluated).
    duration : float, optional
        Simulated time, s (the task's by default); ``N = round(duration / tau)`` rows.
    initial_pose : array_like (6,), optional
        True pose at ``t = 0`` (home by default).
    max_step : float, optional
        Largest integrator step, s.  Default: ``tau`` with ``check="event"`` -- scipy looks for a
        sign change of ``J`` only at the ends of steps, so an excursion of ``J`` above zero shorter
        than a step could be stepped over; none (``inf``) with ``check="sample"``, as ode45 per period.
    min_dwell : float
        ``check="event"`` only: after an update the trigger is not checked for this long, s (time
        regularisation); at its end ``J > 0`` is an update at once.  0 (the default): the plain
        continuous-time trigger, which on the paper's model fires ever faster (see the module).
    integrator : {"compiled", "scipy"}
        ``check="event"``: ``"compiled"`` runs scipy's RK45 algorithm (steps, error control, dense
        output, the event by Brent's method) as one compiled call (``etzd._core.events``; equal
        to ``solve_ivp`` to rounding; an 8 s run about fifty times faster); ``"scipy"`` calls
        ``solve_ivp`` itself.  ``check="sample"`` always calls ``solve_ivp``.

    Returns
    -------
    SimulationResult
        One row per sample ``t_k``: error, pose, the input held at ``t_k`` (after a recomputation
        at ``t_k``), leg lengths, ``J`` at ``t_k`` with the input held before it (ZD: 1);
        ``updated[k]``: ``u`` recomputed in ``[t_k, t_(k+1))``.  ``params`` as :func:`etzd.simulate`'s,
        ``discretisation`` ``"continuous-event"`` / ``"continuous-sample"`` (a :class:`etzd.RunConfig`'s
        own name when run from one), and under ``derived`` also ``rtol``, ``atol``, ``max_step`` and
        ``events``: how many times ``u`` was recomputed (continuous ZD: the right-hand side's
        evaluations), which ``metrics["update_count"]`` reports.

    Raises
    ------
    EtzdError
        Bad arguments (one line).
    SimulationError
        The run failed at some time (singular Jacobian, forward kinematics, a leg leaving its
        stroke, the integrator, Zeno behaviour); ``exc.result`` holds the rows before it.
    """
    task, tau, duration, n = _checked(platform, task, controller, plant, jacobian, check, tau, duration)
    opts = _options(rtol, atol, max_step, tau, check)
    min_dwell = non_negative_number("min_dwell", min_dwell, maximum=MAX_TIME, unit="s")
    if integrator not in INTEGRATORS:
        raise EtzdError(f"integrator: expected one of {list(INTEGRATORS)}, got {integrator!r}")
    kind = JACOBIAN_KINDS[jacobian]
    pose0 = initial_pose_of(platform, initial_pose)
    pose_d, twist_d = task_arrays(platform, task, tau, n, True)
    code = CONTINUOUS_PLANTS[plant]
    controller.reset()
    trigger = controller.trigger
    rule = (np.ascontiguousarray(trigger.params, float), controller.state, np.zeros(L.SIG_SIZE))
    ctx = _context(platform, code, kind, controller, pose0, tau)
    system = _System(ctx, _grid(task, tau, n, pose_d, twist_d), ensure_compiled(trigger.kernel_function), rule)
    law = isinstance(trigger, AlwaysTrigger)
    y0 = pose0.copy() if code == L.CT_PLANT_POSE else platform.leg_lengths(pose0)
    record = _Record(np.arange(n) * tau)
    params = run_params(task, controller, get_plant(plant), get_actuator("ideal"), jacobian, tau, duration, n,
                        pose0, None, platform, discretisation=f"continuous-{check}")  # fmt: skip
    # the integrator's settings, which a named discretisation fixes
    params["derived"].update({"rtol": opts["rtol"], "atol": opts["atol"]})
    params["derived"]["max_step"] = opts["max_step"] if np.isfinite(opts["max_step"]) else None
    failure = None
    try:  # a failure keeps the rows before it
        if check == "sample":
            _run_samples(system, y0, record, dict(opts), tau, controller.trigger)
        elif integrator == "compiled":
            _run_compiled(system, y0, record, opts, min_dwell, law)
        elif not law:
            _run_events(system, y0, record, opts, min_dwell, MAX_EVENTS_PER_SAMPLE)
        else:
            _run_law(system, y0, record, opts)
    except _Stop as stop:
        failure = stop
    record.events = record.events or len(record.event_times)
    params["derived"]["events"] = int(record.events)
    return _result(platform, system, record, pose_d, twist_d, params, failure)
