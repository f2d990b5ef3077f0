# Sourced by the scripts in this folder: makes (or refreshes) ./.venv with musclesim
# and its extras installed, then puts it first on PATH. Needs only python3 >= 3.11 and pip.
# Every dependency is installed at the version of the tested lock, constraints.txt (updated
# deliberately: scripts/constraints.sh), so the main job and the tests run on the versions that passed.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${MUSCLESIM_VENV:-$root/.venv}"
py="${PYTHON:-python3}"
stamp="$venv/.musclesim-installed"
lock="$root/constraints.txt"
if [ ! -x "$venv/bin/python" ]; then
    echo "musclesim: creating $venv" >&2
    "$py" -m venv "$venv"
fi
if [ ! -f "$stamp" ] || [ "$root/pyproject.toml" -nt "$stamp" ] || [ "$lock" -nt "$stamp" ] || [ "$0" -nt "$stamp" ] || [ "${BASH_SOURCE[0]}" -nt "$stamp" ]; then
    echo "musclesim: installing the package and its dependencies into $venv (versions: $lock)" >&2
    "$venv/bin/python" -m pip install -q --upgrade pip >&2
    "$venv/bin/python" -m pip install -q -c "$lock" -e "$root[test,dask,parquet,gym,docs]" >&2
    # MyoSuite's models, as data for the tests and benchmarks (musclesim convert): its metadata pins
    # mujoco<4, although MuJoCo 4.2 builds and steps its models, so never as a dependency
    "$venv/bin/python" -m pip install -q --no-deps myo-sim==0.2.4 >&2 \
        || echo "musclesim: myo-sim not installed; the MyoSuite tests will be skipped" >&2
    touch "$stamp"
fi
export PATH="$venv/bin:$PATH"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
cd "$root"
