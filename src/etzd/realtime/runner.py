"""The real-time runner: the simulator's loop on a clock, its actuator and plant a hardware interface.

:func:`run_realtime` runs :func:`etzd._core.loop.run_loop` -- the simulator's one loop, through
its Python definition, which calls the same compiled measurement, trigger and law kernels --
with two Python stages in place of the actuator and the plant:

* the *link* (actuator stage): on an update ``hardware.write(k, u)``, otherwise ``hardware.idle(k)``
  (the period-mean feed-forward holds run their own kernel here, the sender's half of the hold, and
  write the packet it made, ``(c, p, lambda)``, which the drive's half applies);
* the *clock* (plant stage): wait for ``t_(k+1)`` (sleep, then spin), then ``hardware.read(...)``
  into the loop's plant output, which the loop measures at the next sample; a reading of another
  step than ``k + 1`` is carried to ``t_(k+1)`` with the drive's twist (:meth:`_Record.take`).

So the measurement step, the trigger, the law and the event rule are the simulator's own, and
any stage the loop runs between the measurement and the trigger (a state estimator) runs here
too.  The drive applies the hold and the limits; what it applied comes back with its next
reading and replaces the loop's record of the applied input.
"""

from __future__ import annotations

import numpy as np

from .. import defaults
from .._core import layout as L
from .._core.jit import ensure_compiled
from .._core.loop import run_loop
from ..actuators import get_actuator
from ..controllers import Controller
from ..errors import EtzdError, SimulationError
from ..geometry import StewartPlatform
from ..plan import plan_run
from ..plants import Plant
from .clock import WallClock, collector_paused
from .codec import CORRECTION_HOLDS, HOLD_CODES
from .interface import DriveLog, HardwareError, HardwareInterface, Measurement, Session
from .timing import RealtimeResult, RealtimeTiming

__all__ = ["run_realtime", "RealtimeError"]

#: s: how far the runner may fall behind the drive's clock when the interface names no watchdog time
DEFAULT_MAX_LAG = 0.1


class RealtimeError(SimulationError):
    """A real-time run ended early (the drive is gone or stopped); ``result`` keeps its samples.

    Parameters
    ----------
    message : str
        One line: the step, what the drive said or did, the samples kept.
    result : RealtimeResult, optional
        The samples before it.
    step : int, optional
        The sample at which it stopped.
    """


class _FellBehind(HardwareError):
    """The runner fell more than ``max_lag`` behind the drive: the drive is alive, and told to stop."""


class _Record:
    """What the runner's two Python stages write each period (preallocated)."""

    def __init__(self, n: int) -> None:
        self.wake = np.zeros(n + 1, dtype=np.int64)  # ns, on the runner's clock
        self.done = np.zeros(n, dtype=np.int64)  # end of sample k's work, ns
        self.step = np.full(n + 1, -1, dtype=np.int64)  # the drive's step read at sample k

    def take(self, measurement: Measurement, k: int, out: np.ndarray, tau: float) -> None:
        """The reading into the loop's plant output; a reading of another step than ``k`` (late
        telemetry, or a late runner) is carried to ``t_k`` with the twist the drive reported,
        ``r + (k - step) tau r_dot`` (and the leg lengths with the applied velocities)."""
        out[:] = measurement.out
        self.step[k] = measurement.step
        lag = k - measurement.step
        if lag:
            out[L.OUT_POSE : L.OUT_POSE + 6] += (lag * tau) * out[L.OUT_TWIST : L.OUT_TWIST + 6]
            out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6] += (lag * tau) * measurement.applied


def run_realtime(
    platform: StewartPlatform,
    task,
    controller: Controller,
    hardware: HardwareInterface,
    tau: float = defaults.TAU,
    duration: float | None = None,
    actuator: str = defaults.ACTUATOR,
    jacobian: str = defaults.JACOBIAN,
    clock=None,
    trigger_input: str = "held",
    lead: float = 0.05,
    check_task: bool = True,
    estimator=None,
    integral_gain: float = 0.0,
    max_lag: float | None = None,
) -> RealtimeResult:
    """Run the control loop against a drive at a fixed period on a clock.

    Parameters
    ----------
    platform : StewartPlatform
    task : Task or str
    controller : Controller
    hardware : HardwareInterface
        :class:`etzd.realtime.SimulatedHexapod` (in-process) or :class:`etzd.realtime.UdpHexapod`.
    tau : float
        Control period, s.
    duration : float, optional
        Run time, s (the task's by default); ``N = round(duration / tau)`` samples.
    actuator : {"zoh", "ideal", "foh", "feedforward", "feedforward-mean", "feedforward-decay"}
        The hold the drive applies (its channel is the network: no simulated delay or loss).
    jacobian : {"exact", "paper"}
        The law's Jacobian.
    clock : WallClock or SimulatedClock, optional
        A :class:`etzd.realtime.WallClock` by default.
    trigger_input : {"held", "new"}
        As in :func:`etzd.simulate`.
    lead : float
        Time from ``start`` to ``t_0``, s (the drive's set-up margin).
    check_task : bool
        Check the path against the workspace first (as :func:`etzd.simulate`).
    estimator : {"none", "kalman"}, Estimator or None
        What the law and the trigger see of the drive's readings (as :func:`etzd.simulate`; the
        prediction uses the command sent, not what the drive applied, which the controller does not
        know when a packet is lost).
    integral_gain : float
        ``lambda_I`` of the integration-enhanced law, 1/s^2 (as :func:`etzd.simulate`).
    max_lag : float, optional
        The most the runner may fall behind the drive, s: when the drive's step read at sample ``k`` is
        more than ``max_lag`` past ``k`` (a runner slower than its clock, still sending, so that the
        drive's watchdog stays fed), the run stops, STOP is sent and the drive ramps its legs to rest.
        None: the drive's watchdog time (the interface's ``watchdog``, as the drive's ACK names it for
        :class:`etzd.realtime.UdpHexapod`), or 0.1 s for an interface without one.

    Returns
    -------
    RealtimeResult
        The simulator's result (arrays, metrics) plus ``timing`` (:class:`RealtimeTiming`).

    Raises
    ------
    EtzdError
        On bad arguments, before anything is sent.
    RealtimeError
        When the drive stops answering or stops its legs, or the runner fell more than ``max_lag``
        behind it; ``exc.result`` keeps the samples so far.
    """
    if not isinstance(hardware, HardwareInterface):
        raise EtzdError(f"hardware: expected an etzd.realtime hardware interface, got {hardware!r}")
    if not isinstance(controller, Controller):  # before the actuator's check, which names the run's hold
        raise EtzdError(f"controller: expected an etzd controller (ZD, ETZD, ...), got {controller!r}")
    if max_lag is not None and (isinstance(max_lag, bool) or not (isinstance(max_lag, (int, float))
                                                                   and 0.0 < max_lag <= 10.0)):  # fmt: skip
        raise EtzdError(f"max_lag: expected a time in (0, 10] s, got {max_lag!r}")
    hold = get_actuator(actuator)
    if hold.name not in HOLD_CODES or getattr(hold, "delay", 0) or getattr(hold, "loss", 0.0):
        raise EtzdError(f"actuator: a real-time run takes one of {', '.join(HOLD_CODES)} without a simulated channel")
    drive = Plant(hardware.plant_name, "the drive behind the hardware interface", advance=None)
    plan = plan_run(platform, task, controller, tau, duration, drive, jacobian, check_task=check_task, actuator=hold,
                    trigger_input=trigger_input, estimator=estimator, integral_gain=integral_gain)  # fmt: skip
    tau, n, kind, actuator = plan.tau, plan.samples, plan.kind, plan.actuator
    pose_d, twist_d = plan.pose_desired, plan.twist_desired
    act_params = np.ascontiguousarray(actuator.params(platform, tau, pose_d, twist_d), float)
    leg_rates = _upload(actuator.name, act_params, n)
    clock = WallClock() if clock is None else clock
    tau_ns = round(tau * 1e9)
    estimator = plan.estimator
    trigger = controller.trigger
    controller.reset()
    rec = np.zeros((n, L.REC_SIZE))
    flags = np.zeros(n, dtype=np.int64)
    status = np.zeros(2, dtype=np.int64)
    log = _Record(n)
    measurement = Measurement()

    sender = ensure_compiled(actuator.kernel_function) if actuator.name in CORRECTION_HOLDS else None
    packet = np.zeros(13)

    def link(ap, ast, k, sig, command, fresh, applied):
        if sender is not None:  # the hold's own kernel makes the packet (and sig[SIG_BELIEVED], for the estimator)
            sender(ap, ast, k, sig, command, fresh, applied)
            if fresh:
                packet[:12] = ast[L.AST_PACKET : L.AST_PACKET + 12]
                packet[12] = sig[L.SIG_LAMBDA]
                hardware.write(k, packet)
            else:
                hardware.idle(k)
            return 0
        if fresh:
            hardware.write(k, command)
        else:
            hardware.idle(k)
        applied[:] = command  # replaced by what the drive reports it applied
        return 0

    def wait_and_read(pp, pst, k, applied, tau_, out):
        log.done[k] = clock.now()
        log.wake[k + 1] = clock.wait_until(t0 + (k + 1) * tau_ns)
        hardware.read(measurement)
        log.take(measurement, k + 1, out, tau)
        behind = measurement.step - (k + 1)
        if behind > lag_steps:
            raise _FellBehind(f"the controller fell {behind} steps ({behind * tau * 1e3:.4g} ms) behind the drive "
                              f"(max_lag {allowed * 1e3:g} ms): sample {k + 1} read the drive's step "
                              f"{measurement.step}; the drive was told to stop")  # fmt: skip
        return L.STATUS_OK

    stages = (ensure_compiled(trigger.kernel_function), link, wait_and_read, estimator.kernel)
    estimator_params = plan.estimator_params()

    def stage_data(trigger_state):
        act_state = actuator.new_state() if sender is not None else np.zeros(1)
        return (np.ascontiguousarray(trigger.params, float), trigger_state, act_params, act_state, np.zeros(1),
                np.zeros(1), estimator_params, estimator.new_state())  # fmt: skip

    _warm_up(plan, stages, stage_data(controller.state.copy()))
    if sender is not None:
        sig = np.zeros(L.SIG_SIZE)
        sig[L.SIG_TAU] = tau
        sender(act_params, actuator.new_state(), 0, sig, np.zeros(6), True, np.zeros(6))
    hardware.log = DriveLog(n)
    hardware.open(Session(platform, tau, n, actuator.name, leg_rates, kind))
    allowed = max_lag if max_lag is not None else getattr(hardware, "watchdog", 0.0) or DEFAULT_MAX_LAG
    lag_steps = max(int(allowed / tau), 1)
    params = plan.params()
    params["plant"] = hardware.plant_name  # the drive names its plant once the session is open
    params["derived"]["hardware"] = hardware.name
    out0 = np.zeros(L.OUT_SIZE)
    failure = None
    with collector_paused():
        t0 = clock.now() + round(lead * 1e9)
        hardware.start(t0)
        log.wake[0] = clock.wait_until(t0)
        hardware.read(measurement)
        log.take(measurement, 0, out0, tau)
        try:
            arguments = plan.loop_arguments(stages, stage_data(controller.state), out0, (rec, flags, status))
            rows = run_loop.py_func(*arguments)
            hardware.stop(n - 1)
        except HardwareError as exc:
            rows, failure = int(status[1]), exc
            if isinstance(exc, _FellBehind):
                try:
                    hardware.stop(rows)
                except HardwareError:
                    pass  # the drive's watchdog stops the legs
    params["initial_pose"] = out0[L.OUT_POSE : L.OUT_POSE + 6].tolist()
    result = _result(rec[:rows], flags[:rows], pose_d[:rows], twist_d[:rows], tau, params, log, hardware, clock, t0)
    result.platform = platform
    if failure is not None:
        raise RealtimeError(
            f"the run stopped at step {rows} (t = {rows * tau:.6g} s): {failure}; {rows} samples kept",
            result=result,
            step=rows,
        ) from None
    if int(status[0]) != L.STATUS_OK:  # pragma: no cover - the loop's own failures (a non-finite command)
        raise RealtimeError(f"the run stopped at step {int(status[1])}: {L.STATUS_MESSAGES[int(status[0])]}",
                            result=result, step=int(status[1]))  # fmt: skip
    return result


def _upload(hold: str, act_params: np.ndarray, n: int) -> np.ndarray | None:
    """What the drive's hold gets at set-up, (n * 6,) m/s: the feed-forward hold's ``l_dot_d(t_k)``, the
    period-mean holds' ``m(t_k)`` (layout ``MFF_*``); None for the others."""
    if hold == "feedforward":
        return act_params[L.ACT_FF :]
    if hold in CORRECTION_HOLDS:
        rows = act_params[L.MFF_ROWS :].reshape(n, L.MFF_ROW)
        return np.ascontiguousarray(rows[:, L.MFF_MEAN : L.MFF_MEAN + 6]).ravel()
    return None


def _warm_up(plan, stages, stage_data) -> None:
    """Two samples of the loop on throw-away arrays of the run's types, so that every compiled
    helper it calls is loaded (or compiled) before the first period, not in it."""
    rows = min(2, plan.samples)

    def quiet(*args):
        return 0

    trigger, _, _, estimator = stages
    path = tuple(a[:rows] for a in (plan.pose_desired, plan.twist_desired, plan.noise))
    setup = (plan.platform.model.copy(), plan.law(), np.zeros(L.OUT_SIZE), plan.options())
    record = (np.zeros((rows, L.REC_SIZE)), np.zeros(rows, dtype=np.int64), np.zeros(2, dtype=np.int64))
    run_loop.py_func(trigger, quiet, quiet, estimator, stage_data, path, setup, record)


def _result(rec, flags, pose_d, twist_d, tau, params, log, hardware, clock, t0) -> RealtimeResult:
    """The loop's record with the drive's own rows (true pose, leg lengths, applied velocities and
    limit flags at each of its steps) where the drive reported them, and the timing."""
    rows = rec.shape[0]
    drive = hardware.log
    seen = ~np.isnan(drive.pose[:rows, 0])
    rec[seen, L.REC_POSE : L.REC_POSE + 6] = drive.pose[:rows][seen]
    rec[seen, L.REC_LENGTHS : L.REC_LENGTHS + 6] = drive.lengths[:rows][seen]
    applied = ~np.isnan(drive.applied[:rows, 0])
    rec[applied, L.REC_U_APPLIED : L.REC_U_APPLIED + 6] = drive.applied[:rows][applied]
    flags[:] = (flags & L.FLAG_UPDATED) | drive.flags[:rows]
    result = RealtimeResult.from_record(rec, flags, pose_d, twist_d, tau, params)
    unseen = {"drive_rows_unseen": int(rows - seen.sum()), "applied_unknown": int(rows - applied.sum())}
    result.timing = RealtimeTiming.from_log(log, rows, round(tau * 1e9), t0, hardware, clock, unseen)
    return result
