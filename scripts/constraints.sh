#!/usr/bin/env bash
# Rewrite constraints.txt (the tested lock) from the versions installed in .venv now:
#   bash scripts/constraints.sh
# The main job (scripts/thesis.sh) and the test command (scripts/test.sh) install from that file, so
# the thesis numbers do not drift with a new MuJoCo, numba or numpy. Update it deliberately: upgrade
# a package in .venv (.venv/bin/python -m pip install -U mujoco), run bash scripts/test.sh, and only
# when it passes run this script and commit the new file with the test result.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${MUSCLESIM_VENV:-$root/.venv}"
{
    sed -n '/^#/p' "$root/constraints.txt" 2>/dev/null | sed '/^# Python /d'
    echo "# Python $("$venv/bin/python" -c 'import platform; print(platform.python_version())'), written $(date -u +%Y-%m-%d) by scripts/constraints.sh"
    "$venv/bin/python" -m pip freeze --exclude-editable --disable-pip-version-check 2>/dev/null \
        | grep -v -i -E '^(musclesim|pip|setuptools|wheel)([=@ ]|$)' | grep -v ' @ '
} > "$root/constraints.txt.tmp"
mv "$root/constraints.txt.tmp" "$root/constraints.txt"
echo "wrote $root/constraints.txt ($(grep -c '==' "$root/constraints.txt") pins)"
