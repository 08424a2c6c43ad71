#!/usr/bin/env bash
# Installs octocell into a fresh prefix with its CMake package, builds the examples against the
# installed package only (pkg-config for C, find_package(octocell) for C++ and LAMMPS), and runs
# them: the C quickstart, the C++ MD loop checked against all pairs (shared and static), and
# LAMMPS with octocell through fix external on 1 and 2 MPI ranks (forces, neighbour lists and
# the union over ranks every step, energies over 1000 steps). Fails on any failed check.
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=$(mktemp -d)
build=build/install-test
rm -rf "$build"
trap 'rm -rf "$prefix"' EXIT

cmake -S . -B "$build/octocell" -DCMAKE_INSTALL_PREFIX="$prefix" >/dev/null
cmake --build "$build/octocell" >/dev/null
cmake --install "$build/octocell" >/dev/null
(cd "$prefix" && find . -type f -o -type l | sort | sed 's/^/installed: /')

# C through pkg-config.
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
# The .pc file's rpath: the program runs without LD_LIBRARY_PATH.
cc -std=c99 -Wall -Wextra -Werror examples/c/quickstart.c $(pkg-config --cflags --libs octocell) -o "$build/quickstart"
env -u LD_LIBRARY_PATH "$build/quickstart" | tail -n 1
soname=$(readelf -d target/release/liboctocell.so | sed -n 's/.*soname: \[\(.*\)\]/\1/p')
readelf -d "$build/quickstart" | grep -q "NEEDED.*\[$soname\]" || { echo "quickstart does not record the soname $soname" >&2; exit 1; }
echo "quickstart needs $soname and runs without LD_LIBRARY_PATH"

# C++ through find_package(octocell), shared and static.
cmake -S examples/cpp_md -B "$build/cpp_md" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$build/cpp_md" >/dev/null
"$build/cpp_md/octocell_md" --check
"$build/cpp_md/octocell_md_static" --cells 5 --steps 300 --check

# LAMMPS with octocell through fix external.
cmake -S examples/lammps -B "$build/lammps" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$build/lammps" >/dev/null
if [ "$(id -u)" -eq 0 ]; then
    export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
lmp_octocell="$build/lammps/lammps_octocell"
for ranks in 1 2; do
    for newton in off on; do
        mpirun --oversubscribe -np "$ranks" "$lmp_octocell" check --steps 1000 --newton "$newton"
    done
    mpirun --oversubscribe -np "$ranks" "$lmp_octocell" energy --steps 1000
done
