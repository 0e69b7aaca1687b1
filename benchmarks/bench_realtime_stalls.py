"""ZD under the controller's stalls, in process on a stalled ``SimulatedClock``: every hold, and a drive
that stops earlier; prints figures, asserts nothing.

Run: ``python benchmarks/bench_realtime_stalls.py [--duration 8]``.  Deterministic (no wall clock): ZD
(lambda 50) on the rhomboid, plant legs, tau = 0.5 ms, the controller stalled 1, 3 and 9 ms at
t = 0.37 s and every second after.  For each hold the MAPE and MAOE against the same hold offline;
then the zero-order hold on a drive that ramps the held velocity to zero once no update has come for
a while (the watchdog's ramp, earlier): what stopping sooner costs a moving path.
"""

from __future__ import annotations

import argparse

import numpy as np

import etzd
from etzd.realtime import SimulatedClock, SimulatedHexapod, run_realtime

PLATFORM = etzd.StewartPlatform.default()
HOLDS = ("zoh", "foh", "feedforward", "feedforward-mean", "feedforward-decay")
LENGTHS = (1e-3, 3e-3, 9e-3)


class RampingHexapod(SimulatedHexapod):
    """The in-process drive with the zero-order hold, but the held velocity ramped linearly to zero over
    ``ramp`` steps once ``after`` steps have passed without an update."""

    def __init__(self, clock, after: int, ramp: int) -> None:
        super().__init__(clock)
        self.after, self.ramp = after, ramp

    def open(self, session) -> None:
        super().open(session)
        self.silent = 0
        self.last = np.zeros(6)

    def read(self, measurement) -> None:
        drive = self.drive
        due = (self.clock.now() - self.t0) // self._tau_ns
        while drive.step_index < due:
            if self._pending is not None:
                self.last[:] = self._pending
                self.silent = 0
            else:
                self.silent += 1
            scale = max(0.0, 1.0 - max(self.silent - self.after, 0) / self.ramp)
            drive.step(self.last * scale, drive.step_index)
            self._pending = None
            self.log.put(drive.step_index, drive.out, drive.applied, drive.flags)
        if drive.step_index == 0:
            self.log.put(0, drive.out, drive.applied, drive.flags)
        measurement.out[:] = drive.out
        measurement.applied[:] = drive.applied
        measurement.flags = drive.flags
        measurement.step = drive.step_index


def stalled(duration: float, hold: str, length: float, make=SimulatedHexapod) -> dict:
    clock = SimulatedClock(stalls=dict.fromkeys(np.arange(0.37, duration, 1.0), length))
    return run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), make(clock), duration=duration, actuator=hold,
                        clock=clock).metrics  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="s per run (default 8)")
    duration = parser.parse_args().duration
    print(f"ZD (lambda 50), rhomboid, stalls of the controller at 0.37 s + n s, {duration:g} s")
    for hold in HOLDS:
        o = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=duration, actuator=hold).metrics
        cells = []
        for length in LENGTHS:
            m = stalled(duration, hold, length)
            cells.append(f"{length * 1e3:g} ms: MAPE {m['MAPE']:.3e} m (x{m['MAPE'] / o['MAPE']:.3f}), "
                         f"MAOE x{m['MAOE'] / o['MAOE']:.3f}")  # fmt: skip
        print(f"  {hold} (offline MAPE {o['MAPE']:.3e} m, MAOE {o['MAOE']:.3e} rad): " + "; ".join(cells))
    o = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=duration).metrics
    for after, ramp in ((2, 2), (1, 8), (50, 50)):
        cells = []
        for length in LENGTHS:
            m = stalled(duration, "zoh", length, lambda clock, a=after, r=ramp: RampingHexapod(clock, a, r))
            cells.append(f"{length * 1e3:g} ms: MAPE x{m['MAPE'] / o['MAPE']:.3f}, MAOE x{m['MAOE'] / o['MAOE']:.3f}")
        print(f"  zoh, ramped to zero after {after * 0.5:g} ms of silence over {ramp * 0.5:g} ms: " + "; ".join(cells))


if __name__ == "__main__":
    main()
