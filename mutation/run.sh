#!/usr/bin/env bash
# Mutation testing of one module group: mutation/run.sh NAME [FRACTION [SEED]], NAME a file mutation/NAME.toml;
# with FRACTION, only a seeded random sample of that fraction of the mutants runs (SEED 0 by default).
# Run from the repository root of a clean checkout with etzd installed from it (the ".[mutation]" extra):
# cosmic-ray rewrites the module's source in place for each mutant and restores it afterwards.
# The session lands in mutation/NAME.sqlite, the surviving mutants' diffs in mutation/NAME.txt; the score is printed.
set -euo pipefail
name=${1:?usage: mutation/run.sh NAME [FRACTION [SEED]] (NAME one of mutation/*.toml)}
config=mutation/$name.toml
session=mutation/$name.sqlite
[ -f "$config" ] || { echo "mutation/run.sh: no config $config" >&2; exit 2; }
rm -f "$session"
cosmic-ray init "$config" "$session"
cr-filter-operators "$session" "$config"
if grep -q '^\[cosmic-ray.filters.line-filter\]' "$config"; then cr-filter-lines --config "$config" "$session"; fi
python mutation/sessions.py skip-annotations "$session"
if [ -n "${2:-}" ]; then python mutation/sessions.py sample "$session" "$2" --seed "${3:-0}"; fi
cosmic-ray exec "$config" "$session"
cr-report --surviving-only --show-diff "$session" > "mutation/$name.txt"
python mutation/sessions.py score "$session"
