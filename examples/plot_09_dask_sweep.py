"""
A sweep on a local Dask cluster
===============================

A :class:`etzd.Study` computes its runs on any :class:`concurrent.futures.Executor`; Dask's
``client.get_executor()`` is one.  :func:`etzd.batch.dask_executor` starts a local cluster
(``"local:N"``: N worker processes on 127.0.0.1) or connects to a scheduler
(``"tcp://host:8786"``), and closes what it started on exit.  Runs travel as configurations and
come back as records, so the results are those of a serial run, bit for bit.  ``etzd sweep
--cluster local:2`` is the same from the command line.

Here: 12 values of gamma on the ellipse, 1 s runs (the paper runs 8 s), on two workers, compared with the serial study.
"""

# %%
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import etzd
from etzd.batch import dask_executor
from etzd.plotting import plot_sweep

gammas = np.geomspace(1, 200, 12)
configs = [etzd.RunConfig("ellipse", "etzd", lam=100, gamma=float(g), duration=1.0) for g in gammas]


# %%
# Dask starts its worker processes by importing the main module afresh, so a script that starts a
# local cluster keeps that under ``if __name__ == "__main__":``.
if __name__ == "__main__":
    with dask_executor(cluster="local:2") as executor:
        on_dask = etzd.Study(configs).run(executor=executor, progress=False)
    with ThreadPoolExecutor(1) as serial:
        here = etzd.Study(configs).run(executor=serial, progress=False)
    same = all(a == b for a, b in zip(on_dask.rows, here.rows, strict=True))
    print(f"{len(on_dask)} runs on Dask, {on_dask.simulated} simulated; identical to the serial study: {same}")
    fig = plot_sweep(on_dask.rows, "gamma", None, metrics=[["update_count"], ["MAPE", "AAPE"]], log_x=True)
