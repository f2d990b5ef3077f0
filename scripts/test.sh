#!/usr/bin/env bash
# The test suite: bash scripts/test.sh [pytest args]. It runs on every core (pytest-xdist: -n auto,
# one test file per worker at a time; MUSCLESIM_TEST_WORKERS=1 for one process, or pass -n N) and
# prints the 15 slowest tests of every run. pytest's exit code 5 (no tests collected) is a failure here.
source "$(dirname "${BASH_SOURCE[0]}")/_env.sh"
workers="${MUSCLESIM_TEST_WORKERS:-auto}"
if [ "$workers" = "1" ] || [ "$workers" = "0" ]; then
    parallel=(-p no:xdist)
else
    parallel=(-n "$workers" --dist loadfile)
fi
set +e
start=$(date +%s)
python -m pytest -q "${parallel[@]}" --durations=15 "$@"
rc=$?
echo "scripts/test.sh: pytest exited $rc after $(( $(date +%s) - start )) s (load average $(cut -d' ' -f1-3 /proc/loadavg))" >&2
if [ "$rc" -eq 5 ]; then
    echo "scripts/test.sh: pytest collected no tests - failing" >&2
    exit 1
fi
exit "$rc"
