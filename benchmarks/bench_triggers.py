"""Updates against accuracy for every trigger x hold, on both tasks; and the speed of each.

Run: ``python benchmarks/bench_triggers.py`` (after ``pip install .``).  lambda = 50, plant legs,
Jacobian exact, 8 s (16 000 samples), noise-free unless stated.  For each task: ZD's MAPE, then
every trigger x hold over a small grid (updates, MAPE / ZD's MAPE, bytes); the best configuration
for each target (fewest updates within the MAPE bound); that configuration with a noisy sensor
(1e-6 m / 1e-6 rad on the pose) and over a channel with delay 2 and loss 0.1; and the wall time of
one run with each trigger and hold against the plain ZD run (medians).  Prints; asserts nothing.
"""

from __future__ import annotations

import statistics
import time

import etzd

LAM = 50.0
TASKS = ("rhomboid", "ellipse")
HOLDS = ("zoh", "foh", "feedforward")
GRID = {
    "etzd": [{"gamma": g} for g in (5.0, 15.0, 50.0)],
    "etzd-floor": [{"gamma": 15.0, "epsilon": e} for e in (1e-6, 2e-6, 3e-6)],
    "threshold": [{"epsilon": e} for e in (1.5e-6, 2e-6, 2.5e-6, 3e-6, 3.5e-6, 4e-6)],
    "relative": [{"sigma": s} for s in (0.005, 0.02, 0.05)],
    "mixed": [{"sigma": s, "delta": d} for s in (0.005, 0.02) for d in (1e-5, 1e-4)],
    "dynamic": [{"sigma": s, "delta": 1e-5, "beta": 200.0, "theta": 1.0} for s in (0.005, 0.02)],
}
# (label, holds allowed, max updates, max MAPE / ZD's)
TARGETS = (
    ("feedforward: <= 2% of ZD's updates at <= 1.5x", ("feedforward",), 320, 1.5),
    ("no preloaded path (zoh or foh): <= 5% at <= 2x", ("zoh", "foh"), 800, 2.0),
)
NOISY = etzd.Sensor(1e-6, 1e-6, seed=0)


def run(task, controller, params, hold, sensor=None, delay=0, loss=0.0):
    cfg = etzd.RunConfig(
        task, controller, LAM, params.get("gamma"), tuple((k, v) for k, v in params.items() if k != "gamma"),
        actuator=hold, sensor=sensor, delay=delay, loss=loss,
    )  # fmt: skip
    return cfg.run().metrics


def describe(params) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in params.items())


def grid(task, zd_mape):
    rows = []
    for controller, settings in GRID.items():
        for params in settings:
            for hold in HOLDS:
                m = run(task, controller, params, hold)
                rows.append((controller, params, hold, m["update_count"], m["MAPE"] / zd_mape, m["bytes_sent"]))
                print(f"  {controller:<10} {describe(params):<44} {hold:<11} {rows[-1][3]:6d} "
                      f"{rows[-1][4]:7.2f}x {rows[-1][5]:9d} B")  # fmt: skip
    return rows


def best(rows, holds, max_updates, max_ratio):
    fits = [r for r in rows if r[2] in holds and r[4] <= max_ratio]
    return min(fits, key=lambda r: r[3]) if fits else None


def median_ms(fn, repeats=15) -> float:
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def speed() -> None:
    platform = etzd.StewartPlatform.default()
    base, base_min = median_ms(lambda: etzd.simulate(platform, "rhomboid", etzd.ZD(LAM)))
    print(f"\nspeed (rhomboid, legs, 8 s; median and min of 15): ZD/zoh {base:.1f} ms, min {base_min:.1f} ms")
    for controller, settings in GRID.items():
        factory = etzd.CONTROLLERS.get(controller)
        for hold in HOLDS:
            controller_ = factory(LAM, **settings[-1])
            ms, least = median_ms(lambda c=controller_, h=hold: etzd.simulate(platform, "rhomboid", c, actuator=h))
            print(f"  {controller:<10} {hold:<11} {ms:6.1f} ms  {ms / base:5.2f}x   min {least / base_min:5.2f}x")
    for hold in ("foh", "feedforward"):
        ms, least = median_ms(lambda h=hold: etzd.simulate(platform, "rhomboid", etzd.ZD(LAM), actuator=h))
        print(f"  zd         {hold:<11} {ms:6.1f} ms  {ms / base:5.2f}x   min {least / base_min:5.2f}x")


def main() -> None:
    for task in TASKS:
        zd = run(task, "zd", {}, "zoh")
        print(f"\n{task}: ZD MAPE {zd['MAPE']:.4g} m, {zd['update_count']} updates, {zd['bytes_sent']} B")
        rows = grid(task, zd["MAPE"])
        for label, holds, max_updates, max_ratio in TARGETS:
            pick = best(rows, holds, max_updates, max_ratio)
            if pick is None:
                print(f"  target {label}: no configuration within {max_ratio}x")
                continue
            controller, params, hold, updates, ratio, sent = pick
            met = "met" if updates <= max_updates else "NOT met"
            print(f"  target {label}: {met}: {controller} ({describe(params)}) + {hold}: {updates} updates, "
                  f"{ratio:.2f}x, {sent} B")  # fmt: skip
            for what, kw in (("noisy sensor", {"sensor": NOISY}), ("delay 2, loss 0.1", {"delay": 2, "loss": 0.1})):
                m = run(task, controller, params, hold, **kw)
                z = run(task, "zd", {}, "zoh", **kw)
                print(f"    {what:<18} {m['update_count']:6d} updates, MAPE {m['MAPE']:.3g} "
                      f"({m['MAPE'] / zd['MAPE']:.2f}x ZD noise-free; ZD under it {z['MAPE'] / zd['MAPE']:.2f}x), "
                      f"{m['bytes_sent']} B")  # fmt: skip
    speed()


if __name__ == "__main__":
    main()
