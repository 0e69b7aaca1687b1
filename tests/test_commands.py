"""Every ``etzd ...`` line of the README's and the docs' ```bash blocks, and of each command's --help
examples, runs (in order, in one scratch folder), and every "# N updates" comment holds.

A line whose comment states an update count runs as written (it must print JSON, --json, to be
checked); the others run on a 0.05 s horizon, with the first two values of a swept grid, three
Monte Carlo seeds and 2 points per experiment grid, which exercises the same parsing, checks and
outputs in a fraction of the time.  Lines that take minutes or start a Dask
cluster are skipped, each with its reason below.
"""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

import etzd
from etzd.batch import parse_seeds
from etzd.cli import EXAMPLES, main

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("**/*.md"))]
CLAIM = re.compile(r"#.*?\b(\d+) updates\b")
#: command lines not run here (a regular expression each), and why
SKIPPED = {
    r"reproduce --out \S+( --resume)?( #.*)?$": (
        "the whole reproduction takes minutes (benchmarks/bench_reproduce.py times it)"
    ),
    r"--only paper-mechanism": "149 implementation variants, about 80 s",
    r"--cluster": "starts a Dask cluster (tests/test_batch.py runs sweeps on one)",
    r"--scheduler": "needs a running Dask scheduler",
    r"--condition \S*,\S*,": "several realistic conditions on both tasks: hundreds of runs, MuJoCo's among them",
    r"^etzd (serve|control) ": "a real-time session over UDP (tests/test_realtime_link.py runs both processes)",
}


def _command_lines(text: str) -> list[str]:
    """The ``etzd`` command lines of the ```bash blocks (continuations joined, ``a; b`` split)."""
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            for part in re.split(r";\s+(?=etzd )", line.strip()):
                if part.startswith("etzd "):
                    lines.append(re.sub(r"\s+", " ", part))
    return lines


def _all_lines() -> list[tuple[str, str]]:
    out = [(str(path.relative_to(ROOT)), line) for path in DOCS for line in _command_lines(path.read_text("utf-8"))]
    out += [(f"etzd {name} --help", line) for name, lines in EXAMPLES.items() for line in lines]
    return out


LINES = _all_lines()
# with pytest -n: every line on one worker, in the documents' order, in one scratch folder (a line may
# read what an earlier one wrote, as `etzd animate runs/...` reads what `etzd run --out runs/` saved)
pytestmark = pytest.mark.xdist_group("commands")


def _shortened(argv: list[str]) -> list[str]:
    """The same command on a 0.05 s horizon (and 2 points per grid), for lines whose output is not checked."""
    command = argv[0]
    extra = []
    if command in ("run", "sweep", "pareto", "reproduce") and "--list" not in argv:
        extra += ["--duration", "0.05"]
    if (
        command in ("pareto", "reproduce")
        and "--list" not in argv
        and "--points" not in argv
        and "--condition" not in argv
    ):
        extra += ["--points", "2"]
    argv = list(argv)
    if "--values" in argv:  # the first two values of the grid
        at = argv.index("--values") + 1
        if ":" in argv[at]:
            start, _, step = (float(x) for x in argv[at].split(":"))
            argv[at] = f"{start:g},{start + step:g}"
        else:
            argv[at] = ",".join(argv[at].split(",")[:2])
    if "--seeds" in argv:  # the first three seeds
        at = argv.index("--seeds") + 1
        argv[at] = ",".join(str(s) for s in parse_seeds(argv[at])[:3])
    if command in ("sweep", "pareto", "reproduce"):
        extra += ["--workers", "1", "--quiet"]
    if command == "reproduce" and "--formats" not in argv:
        extra += ["--formats", "png"]
    return [*argv, *extra]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """A folder with the files the documented commands name (a path CSV, a platform TOML)."""
    folder = tmp_path_factory.mktemp("commands")
    task = etzd.tasks.get("ellipse")
    t = np.arange(0.0, 8.0 + 1e-9, 0.01)
    np.savetxt(
        folder / "my_path.csv", np.column_stack([t, task.pose(t)]), delimiter=",", header="t,x,y,z,phi,theta,psi"
    )
    (folder / "my_path.csv").write_text((folder / "my_path.csv").read_text().lstrip("# "))
    etzd.StewartPlatform.default().to_toml(folder / "my_hexapod.toml")
    return folder


def test_the_documents_have_command_lines():
    sources = {source for source, _ in LINES}
    assert "README.md" in sources and "etzd run --help" in sources
    assert sum(1 for _, line in LINES if CLAIM.search(line)) >= 4


@pytest.mark.parametrize(
    ("source", "line"),
    [
        pytest.param(
            source,
            line,
            marks=[pytest.mark.skip(reason=why) for key, why in SKIPPED.items() if re.search(key, line)][:1],
            id=f"{source}: {line[:70]}",
        )
        for source, line in LINES
    ],
)
def test_command_line_runs_and_its_claim_holds(scratch, monkeypatch, capsys, source, line):
    monkeypatch.chdir(scratch)
    claim = CLAIM.search(line)
    argv = shlex.split(line, comments=True)[1:]
    if claim is not None:
        assert "--json" in argv, f"{source}: '{line}' states a count but prints no JSON to check it by"
    else:
        argv = _shortened(argv)
    if "mujoco" in argv:
        pytest.importorskip("mujoco", reason="the MuJoCo extra is not installed")
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, f"{source}: '{line}' exited {code}: {err}"
    if claim is not None:
        assert json.loads(out)["update_count"] == int(claim.group(1)), f"{source}: '{line}'"
