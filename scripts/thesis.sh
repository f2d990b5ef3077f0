#!/usr/bin/env bash
# The main job: reproduce the thesis experiments at default fidelity and write a report.
# Extra arguments go to `musclesim run thesis` (e.g. --out DIR, --quick, --force).
source "$(dirname "${BASH_SOURCE[0]}")/_env.sh"
exec musclesim run thesis "$@"
