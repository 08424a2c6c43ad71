#!/usr/bin/env bash
# Builds the LAMMPS plugin against the installed octocell package and the Python wheel of
# LAMMPS 22 Jul 2025 (PLUGIN package, MPICH ABI), then checks pair_style lj/cut/octocell
# against lj/cut on 1 and 2 ranks (check.py). Installs what it needs on a fresh Debian machine:
# mpich and libmpich-dev by apt, the wheel by pip into build/lammps-wheel (a venv, so that its
# `lmp` does not shadow Debian's on PATH).
#   lammps_plugin/run.sh          build and check
#   lammps_plugin/run.sh timing   build, then print the timing table of docs/mpi.md
set -euo pipefail
cd "$(dirname "$0")/.."
LAMMPS_WHEEL=lammps==2025.7.22.4.0
venv=build/lammps-wheel

need=()
for p in mpich libmpich-dev; do dpkg -s "$p" >/dev/null 2>&1 || need+=("$p"); done
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >/dev/null
fi
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -c "import lammps" 2>/dev/null || "$venv/bin/pip" install -q --disable-pip-version-check "$LAMMPS_WHEEL"
lammps_dir=$("$venv/bin/python" -c "import lammps, os; print(os.path.dirname(lammps.__file__))")
lmp="$lammps_dir/lmp"
# The wheel links libmpi.so.12, MPICH's ABI, which Debian's libmpich12 ships as libmpich.so.12.
mkdir -p "$venv/mpich-abi"
ln -sf "$(dpkg -L libmpich12 | grep '/libmpich\.so\.12$' | head -n 1)" "$venv/mpich-abi/libmpi.so.12"
export LD_LIBRARY_PATH="$PWD/$venv/mpich-abi${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"

prefix=build/plugin-test/prefix
cmake -S . -B build/plugin-test/octocell -DCMAKE_INSTALL_PREFIX="$PWD/$prefix" -DOCTOCELL_CARGO_TARGET_DIR="$PWD/target" >/dev/null
cmake --build build/plugin-test/octocell >/dev/null
cmake --install build/plugin-test/octocell >/dev/null
cmake -S lammps_plugin -B build/plugin-test/plugin -DCMAKE_PREFIX_PATH="$PWD/$prefix" \
    -DPython3_EXECUTABLE="$PWD/$venv/bin/python" -DMPI_CXX_COMPILER=mpicxx.mpich >/dev/null
cmake --build build/plugin-test/plugin >/dev/null
plugin="$PWD/build/plugin-test/plugin/octocellplugin.so"
echo "plugin: $plugin, LAMMPS: $("$lmp" -h | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - \(.*\)$/\1/p' | head -n 1)"

if [ "${1:-}" = timing ]; then
    python3 lammps_plugin/timing.py "$lmp" "$plugin" mpiexec.mpich "${2:-3}"
else
    python3 lammps_plugin/check.py "$lmp" "$plugin" mpiexec.mpich
fi
