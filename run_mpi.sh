#!/usr/bin/env bash
# pisph launcher: installs what is missing on first use, then
#   ./run_mpi.sh case NAME [key=value ...] [--out DIR] [-petsc_option ...]   run a case on NP ranks
#   ./run_mpi.sh run SCENE.toml [...]                                       run a scene file
#   ./run_mpi.sh list                                                       list the cases
#   ./run_mpi.sh test [pytest args]                                         the test suite
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv="$here/.venv"
debian_packages=(petsc-dev libhypre-dev python3-petsc4py python3-mpi4py openmpi-bin libopenmpi-dev python3-venv)

ensure_installed() {
    local missing=()
    for pkg in "${debian_packages[@]}"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
    done
    if ((${#missing[@]})); then
        echo "run_mpi.sh: installing Debian packages: ${missing[*]}" >&2
        local sudo=""; [[ $(id -u) -eq 0 ]] || sudo="sudo"
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
    fi
    # Debian's petsc4py and mpi4py are built for /usr/bin/python3 and numpy < 2.
    [[ -x "$venv/bin/python" ]] || /usr/bin/python3 -m venv --system-site-packages "$venv"
    local stamp="$venv/.pisph-installed"
    if [[ ! -f "$stamp" || "$here/pyproject.toml" -nt "$stamp" ]]; then
        echo "run_mpi.sh: installing pisph into $venv" >&2
        "$venv/bin/pip" install -q --disable-pip-version-check -e "$here[test]"
        touch "$stamp"
    fi
}

ensure_installed
# Open MPI as root on a small machine.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
# vader's single-copy transfer (CMA) needs ptrace rights that many containers withhold, and large messages then
# fail ("Read -1, expected ..., errno = 1"; e.g. harp-lab/slog-lang1#20); plain shared-memory copies work
# everywhere. Here CMA works too (as root); bench/scaling.py runs without this setting, no difference measured.
export OMPI_MCA_btl_vader_single_copy_mechanism=none
if [[ "${1:-}" == "test" ]]; then
    shift
    cd "$here"
    exec "$venv/bin/python" -m pytest "$@"
fi
# NP ranks (default 2); single-rank runs: NP=1.
exec mpirun -n "${NP:-2}" --oversubscribe --quiet "$venv/bin/python" -m pisph "$@"
