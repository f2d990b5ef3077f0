#!/usr/bin/env bash
# The test suite. pytest's exit code 5 (no tests collected) is a failure here.
source "$(dirname "${BASH_SOURCE[0]}")/_env.sh"
set +e
python -m pytest -q "$@"
rc=$?
if [ "$rc" -eq 5 ]; then
    echo "scripts/test.sh: pytest collected no tests - failing" >&2
    exit 1
fi
exit "$rc"
