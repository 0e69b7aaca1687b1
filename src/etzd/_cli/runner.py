"""The run store and executor of a batch command (``etzd sweep``, ``pareto``, ``pareto --condition``)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["batch_runner"]


def batch_runner(args: argparse.Namespace, executor):
    """The :class:`etzd.batch.Runner` of a batch command: its store ``OUT/runs``, ``--workers``,
    ``--resume``, a progress bar unless ``--quiet``, and ``executor`` (None: the local pool)."""
    from ..batch import Runner

    return Runner(
        Path(args.out) / "runs", workers=args.workers, resume=args.resume, progress=not args.quiet, executor=executor
    )
