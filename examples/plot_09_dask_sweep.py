"""
A sweep on a local Dask cluster
===============================

A :class:`etzd.Study` computes its runs on any :class:`concurrent.futures.Executor`; Dask's
``client.get_executor()`` is one.  :func:`etzd.batch.dask_executor` connects to a scheduler
(``scheduler="tcp://host:8786"``) or starts a local cluster of worker processes
(``cluster="local:N"``, what ``etzd sweep --cluster local:N`` does), and closes what it started on
exit.  Runs travel as configurations and come back as records, so the results are those of a serial
run, bit for bit.

Here the cluster is one of your own: a Dask ``LocalCluster`` of two thread workers in this process
(it starts in a second; worker processes would each import etzd first), reached through its
scheduler's address.  12 values of gamma on the ellipse, 1 s runs (the paper's are 8 s), compared
with the serial study.
"""

# %%
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from dask.distributed import LocalCluster

import etzd
from etzd.batch import dask_executor
from etzd.plotting import plot_sweep

gammas = np.geomspace(1, 200, 12)
configs = [etzd.RunConfig("ellipse", "etzd", lam=100, gamma=float(g), duration=1.0) for g in gammas]

with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
    with dask_executor(scheduler=cluster.scheduler_address) as executor:
        on_dask = etzd.Study(configs).run(executor=executor, progress=False)
with ThreadPoolExecutor(1) as serial:
    here = etzd.Study(configs).run(executor=serial, progress=False)
same = all(a == b for a, b in zip(on_dask.rows, here.rows, strict=True))
print(f"{len(on_dask)} runs on Dask, {on_dask.simulated} simulated; identical to the serial study: {same}")

# %%
# Worker processes
# ----------------
# ``dask_executor(cluster="local:2")`` starts two worker processes instead.  Dask starts them by
# importing the main module afresh, so a script that does so keeps it under
# ``if __name__ == "__main__":``.
fig = plot_sweep(on_dask.rows, "gamma", None, metrics=[["update_count"], ["MAPE", "AAPE"]], log_x=True)
