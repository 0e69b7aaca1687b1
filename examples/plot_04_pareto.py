"""
The Pareto study of triggers and holds
======================================

Which trigger, with which hold, sends the fewest updates for a given accuracy?  Every trigger of
:data:`etzd.studies.pareto.TRIGGER_GRID` runs over its parameter range with each hold (``zoh``,
``foh``, ``feedforward``) on the consistent model at ``lambda = 50``; a run is on the front when no
other run has both fewer updates (or bytes) and a smaller MAPE.  ``etzd pareto`` runs 10 values of
each range over 8 s; here 3 values (109 runs) over the full 8 s rhomboid.
"""

# %%
import tempfile
from concurrent.futures import ThreadPoolExecutor

from etzd.batch import Runner
from etzd.plotting import plot_pareto
from etzd.studies.pareto import describe, pareto_study

out = tempfile.mkdtemp(prefix="etzd-pareto-")
with ThreadPoolExecutor(1) as serial:
    study = pareto_study("rhomboid", out, Runner(executor=serial, progress=False), points=3)
reference = study.summary["reference"]
print(f"{len(study.rows)} runs; ZD: {reference['update_count']} updates, MAPE {reference['MAPE']:.3e} m")

# %%
# The front in (updates, MAPE)
# ----------------------------
front = sorted((r for r in study.rows if r["front_updates"]), key=lambda r: r["update_count"])
for row in front:
    print(f"{row['update_count']:>6} updates  MAPE {row['MAPE']:.3e} m  {describe(row)}")

# %%
# The best configuration per target
# ---------------------------------
for target in study.summary["targets"].values():
    best = target["best"]
    if best is None:
        print(f"{target['label']}: no run within the error bound on this grid")
    else:
        verdict = "met" if best["met"] else "not met"
        print(
            f"{target['label']}: {describe(best)}, {best['update_count']} updates, "
            f"{best['MAPE_ratio']:.2f}x ZD's MAPE ({verdict})"
        )

# %%
# The figure ``etzd pareto`` writes, here returned instead of saved.
ref = {m: reference[m] for m in ("MAPE", "update_count", "bytes_sent")}
fig = plot_pareto(study.rows, ref, None, title="rhomboid: every trigger x hold (3 values per range)")
