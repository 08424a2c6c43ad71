#!/usr/bin/env bash
# Installs what building and testing octocell needs on a fresh Debian machine, skipping what is
# there: cmake (chemfiles' C++ core, the installable package), pkg-config, a C/C++ compiler,
# valgrind (C tests), LAMMPS with Open MPI (reference lists, the fix external example), ASE, vesin,
# numpy and pytest (Python tests), build and wheel (the wheel and sdist test), matplotlib (plots of
# the examples and docs), and
# the pinned cbindgen (header drift check), MPICH (the LAMMPS wheel of lammps_plugin/run.sh, which
# installs that wheel into a venv of its own).
# `scripts/setup.sh main` installs only what the main job needs (cmake and a C++ compiler, to
# build chemfiles' core for the command-line tool): a first run takes a minute or two.
set -euo pipefail
CBINDGEN_VERSION=0.29.4
APT_PACKAGES=(cmake pkg-config gcc g++ valgrind python3 lammps liblammps-dev python3-lammps openmpi-bin libopenmpi-dev mpich libmpich-dev)
PIP_PACKAGES=(numpy ase pytest matplotlib vesin build wheel)
if [ "${1:-}" = main ]; then
    APT_PACKAGES=(cmake gcc g++)
    PIP_PACKAGES=()
fi

need=()
for p in "${APT_PACKAGES[@]}"; do
    dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >/dev/null
fi
missing=()
for p in "${PIP_PACKAGES[@]}"; do
    python3 -c "import $p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    python3 -m pip install -q --disable-pip-version-check "${missing[@]}"
fi
if [ "${1:-}" != main ] && [ "$(cbindgen --version 2>/dev/null)" != "cbindgen $CBINDGEN_VERSION" ]; then
    cargo install --locked cbindgen --version "$CBINDGEN_VERSION"
fi
