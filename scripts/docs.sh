#!/usr/bin/env bash
# The documentation site: bash scripts/docs.sh [--quick] [OUTDIR]   (default OUTDIR docs/_build/html)
# Warnings are errors (-W --keep-going), every reference must resolve (-n). The build first checks that
# every generated table matches its source (scripts/doc_tables.py --check), then runs the tutorials
# (--quick: at reduced fidelity, as the tests do). It uses the test command's environment (.venv, made
# and kept by scripts/_env.sh with the docs extra; after `bash scripts/test.sh` nothing is installed or
# compiled again) and prints each phase as it goes (Sphinx's own progress lines included).
source "$(dirname "${BASH_SOURCE[0]}")/_env.sh"
if [ "${1:-}" = "--quick" ]; then
    export MUSCLESIM_DOCS_QUICK=1
    shift
fi
out="${1:-docs/_build/html}"
start=$(date +%s)
echo "docs: checking the generated tables (scripts/doc_tables.py --check)" >&2
python scripts/doc_tables.py --check
echo "docs: building $out with $(python -c 'import sys; print(sys.prefix)') (the CLI, scenario, environment and API pages, then the tutorials${MUSCLESIM_DOCS_QUICK:+ at --quick})" >&2
set +e
python -m sphinx -W --keep-going -n -b html -c docs/_sphinx -d "${out%/}.doctrees" docs "$out"
rc=$?
echo "docs: sphinx exited $rc after $(( $(date +%s) - start )) s -> $out/index.html" >&2
exit "$rc"
