"""Helpers around cosmic-ray sessions (see docs/guide/testing.md).

``python mutation/sessions.py skip-annotations SESSION``
    Mark as skipped every pending mutant that lies inside a type annotation.  Every target module
    starts with ``from __future__ import annotations``, so an annotation is never evaluated and
    ``np.ndarray | None`` -> ``np.ndarray - None`` is equivalent by construction.
``python mutation/sessions.py retest SESSION``
    Forget the results of the surviving mutants, so that ``cosmic-ray exec`` runs those again (after
    tests were added; a killed mutant stays killed as long as no test is weakened).
``python mutation/sessions.py sample SESSION FRACTION [--seed N]``
    Keep a seeded random ``FRACTION`` of the pending mutants and mark the others skipped: an unbiased
    estimate of a module's score when the whole run would take too long.
``python mutation/sessions.py score SESSION [SESSION ...]``
    Killed, survived and skipped mutants per session, and the score ``killed / (killed + survived)``
    (a timeout counts as killed: the mutant hangs the tests).
"""

from __future__ import annotations

import argparse
import ast
import random
import sqlite3
import sys
from collections import Counter
from pathlib import Path

from cosmic_ray.work_db import WorkDB, use_db
from cosmic_ray.work_item import TestOutcome, WorkerOutcome, WorkResult

FUTURE = "from __future__ import annotations"


def annotation_spans(source: str) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """The ``((line, col), (end_line, end_col))`` span of every annotation in a module."""
    spans = []
    for node in ast.walk(ast.parse(source)):
        notes = []
        if isinstance(node, ast.arg | ast.AnnAssign) and node.annotation is not None:
            notes.append(node.annotation)
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.returns is not None:
            notes.append(node.returns)
        spans += [((n.lineno, n.col_offset), (n.end_lineno, n.end_col_offset)) for n in notes]
    return spans


def skip_annotations(session: str) -> int:
    """Mark the pending mutants inside annotations as skipped; returns how many."""
    spans: dict[str, list] = {}
    skipped = 0
    with use_db(session, WorkDB.Mode.open) as db:
        for item in list(db.pending_work_items):
            for mutation in item.mutations:
                path = str(mutation.module_path)
                if path not in spans:
                    source = Path(path).read_text()
                    spans[path] = annotation_spans(source) if FUTURE in source else []
                start = tuple(mutation.start_pos)
                if any(lo <= start < hi for lo, hi in spans[path]):
                    db.set_result(
                        item.job_id,
                        WorkResult(output="inside an annotation", worker_outcome=WorkerOutcome.SKIPPED),
                    )
                    skipped += 1
                    break
    return skipped


def retest(session: str) -> int:
    """Forget the surviving mutants' results (they are pending again); returns how many."""
    with use_db(session, WorkDB.Mode.open):  # refuses a file that is not a session
        pass
    with sqlite3.connect(session) as db:  # cosmic-ray's WorkDB has no call to forget a result
        return db.execute("DELETE FROM work_results WHERE test_outcome = ?", (TestOutcome.SURVIVED.name,)).rowcount


def sample(session: str, fraction: float, seed: int = 0) -> tuple[int, int]:
    """Skip all but a seeded random ``fraction`` of the pending mutants; returns (kept, skipped)."""
    if not 0.0 < fraction <= 1.0:
        raise SystemExit(f"sample: FRACTION must be in (0, 1], got {fraction}")
    with use_db(session, WorkDB.Mode.open) as db:
        jobs = sorted(item.job_id for item in db.pending_work_items)
        kept = set(random.Random(seed).sample(jobs, round(fraction * len(jobs))))
        for job in jobs:
            if job not in kept:
                db.set_result(job, WorkResult(output="not in the sample", worker_outcome=WorkerOutcome.SKIPPED))
    return len(kept), len(jobs) - len(kept)


def score(session: str) -> tuple[Counter, float]:
    """The outcome counts of a session and its score (NaN with nothing run)."""
    counts: Counter = Counter()
    with use_db(session, WorkDB.Mode.open) as db:
        for _job, result in db.results:
            if result.worker_outcome == WorkerOutcome.SKIPPED:
                counts["skipped"] += 1
            elif result.test_outcome == TestOutcome.KILLED:
                counts["timeout" if result.output == "timeout" else "killed"] += 1
            elif result.test_outcome == TestOutcome.SURVIVED:
                counts["survived"] += 1
            else:
                counts["other"] += 1
        counts["pending"] = sum(1 for _ in db.pending_work_items)
    killed = counts["killed"] + counts["timeout"]
    run = killed + counts["survived"]
    return counts, (killed / run if run else float("nan"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("skip-annotations").add_argument("session")
    sub.add_parser("retest").add_argument("session")
    sampling = sub.add_parser("sample")
    sampling.add_argument("session")
    sampling.add_argument("fraction", type=float)
    sampling.add_argument("--seed", type=int, default=0)
    sub.add_parser("score").add_argument("sessions", nargs="+")
    args = parser.parse_args(argv)
    if args.command == "skip-annotations":
        print(f"{args.session}: {skip_annotations(args.session)} mutants inside annotations skipped")
        return 0
    if args.command == "sample":
        kept, skipped = sample(args.session, args.fraction, args.seed)
        print(f"{args.session}: {kept} mutants kept, {skipped} left out of the sample")
        return 0
    if args.command == "retest":
        print(f"{args.session}: {retest(args.session)} surviving mutants to run again")
        return 0
    for session in args.sessions:
        counts, value = score(session)
        detail = ", ".join(f"{k} {counts[k]}" for k in ("killed", "timeout", "survived", "skipped", "pending", "other"))
        print(f"{Path(session).stem}: {value:.1%} killed ({detail})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
