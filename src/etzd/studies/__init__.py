"""General studies on the batch runner, used by the command line and by the paper's reproduction.

:mod:`etzd.studies.pareto`: every trigger x hold over its parameter range, updates (and bytes) against
accuracy, the Pareto fronts and the best configuration per target (``etzd pareto``).  Its names are
imported from that module: importing this package loads no study.
"""

__all__: list[str] = []
