#!/usr/bin/env bash
# Every test of the project, from a fresh machine: installs what is missing, then formatting,
# lints, header drift, Rust tests (unit, property, hard cases, memory, doc), docs, C tests under
# AddressSanitizer and valgrind, the Python front end, the reference comparison with ASE and
# LAMMPS (its report written to a temporary folder and compared with docs/validation.md), and
# the command-line tool on the shipped default system. Nothing tracked is rewritten.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"

# Each step's heading says how much disk is left: a CI machine once ran out of it.
step() { printf '\n== %s (%s free)\n' "$*" "$(df -h --output=avail . | tail -n 1 | tr -d ' ')"; }

step "format"
cargo fmt --all -- --check

step "header drift: include/octocell.h against cbindgen"
generated=$(mktemp)
cbindgen --quiet --config c_api/cbindgen.toml --crate octocell-c --output "$generated" c_api
diff -u include/octocell.h "$generated"
rm -f "$generated"


step "the library and the C ABI at the declared minimum Rust version"
msrv=$(sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml)
rustup toolchain list | grep -q "^$msrv" || rustup toolchain install "$msrv" --profile minimal
CARGO_TARGET_DIR=target/msrv cargo "+$msrv" check --quiet -p octocell -p octocell-c
echo "rustc $msrv: octocell and octocell-c build"

step "clippy"
cargo clippy --release --workspace --all-targets -- -D warnings

step "Rust tests"
cargo test --release --workspace

step "fuzzing: octree and grid against brute force on arbitrary systems (2 minutes)"
FUZZ_SECONDS=${FUZZ_SECONDS:-120} cargo test --release --test fuzz -- --ignored --nocapture 2>&1 | grep -E "^fuzz:|test result|panicked|minimal"

step "docs"
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps --quiet

step "crates: cargo package of octocell, octocell-c and octocell-cli, without a warning"
# All three packed together (octocell-c and the tool depend on the unpublished octocell); the
# library and the C ABI are then built from their packages. The tool's package is not built
# here: that is a debug build of chemfiles' C++ core (7.5 minutes), done by hand. Offline: the
# steps above fetched every dependency, and the registry's index is one more thing to fail.
# Cargo verifies octocell-c against octocell unpacked from a temporary registry into
# $CARGO_HOME/registry/src, and reuses an unpacked copy of the same version left there by an
# earlier run: a cached home then builds octocell-c against an old octocell. Both go first.
rm -rf target/package "${CARGO_HOME:-$HOME/.cargo}"/registry/src/*/octocell-[0-9]* \
    "${CARGO_HOME:-$HOME/.cargo}"/registry/src/*/octocell-c-[0-9]*
if ! packaged=$(cargo package --offline --allow-dirty --no-verify -p octocell -p octocell-c -p octocell-cli 2>&1) \
    || echo "$packaged" | grep -q "^warning"; then
    echo "$packaged"; exit 1
fi
# The verify build's output is shown whole when it fails or warns (a filter once hid an error).
if ! verified=$(cargo package --offline --quiet --allow-dirty -p octocell -p octocell-c 2>&1) \
    || echo "$verified" | grep -q "^warning"; then
    echo "$verified"; df -h . | tail -1; exit 1
fi
for crate in octocell octocell-c octocell-cli; do
    echo "$crate: $(tar tzf "target/package/$crate-$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1).crate" | sed 's|^[^/]*/||' | grep -v '^$' | tr '\n' ' ')"
done

step "Miri over the C shims (cargo +nightly miri test -p octocell-c --lib)"
if ! rustup toolchain list | grep -q '^nightly'; then
    rustup toolchain install nightly --profile minimal --component miri --component rust-src
elif ! rustup component list --toolchain nightly --installed | grep -q '^miri'; then
    rustup component add --toolchain nightly miri rust-src
fi
cargo +nightly miri test --quiet -p octocell-c --lib

step "C tests (AddressSanitizer and UBSan, valgrind, out of memory, a fuzz of the ABI, 8 threads under ThreadSanitizer)"
tests/c/run.sh

step "install the C package, build the examples against it, LAMMPS fix external on 1 and 2 ranks"
start=$(date +%s)
tests/install/run.sh
echo "install and examples took $(( $(date +%s) - start )) s"

step "LAMMPS plugin: pair_style lj/cut/octocell against lj/cut (LAMMPS 22 Jul 2025 wheel, MPICH, 1 and 2 ranks)"
lammps_plugin/run.sh

step "Python front end (pip install of python/, then pytest: ASE, vesin, the wheel and the sdist)"
python3 -m pip install -q --disable-pip-version-check ./python
python3 -m pytest -q tests/python -p no:cacheprovider
python3 -m pytest -q --doctest-modules --pyargs octocell -p no:cacheprovider

step "README examples (Python and C; the Rust ones ran as doctests)"
python3 scripts/readme_examples.py

step "reference comparison with ASE and LAMMPS (report against docs/validation.md)"
reports=$(mktemp -d)
python3 tests/python/validation.py "$reports/validation.md" 2>/dev/null
if ! diff -u docs/validation.md "$reports/validation.md"; then
    echo "docs/validation.md drifted from what the comparison now reports (diff above):"
    echo "regenerate it with python3 tests/python/validation.py"
    exit 1
fi

step "examples: the Rust quickstart, a Lennard-Jones droplet on the Verlet list, an SPH free fall"
cargo run --release --quiet --example quickstart
cargo run --release --quiet --example md -- droplet --n 1000 --steps 200
# Built with the workspace's features: `-p octocell-sph` alone resolves its build tools'
# features differently (cc without "parallel") and would build chemfiles' C++ core a second time.
cargo build --release --quiet --workspace --bins
sph_out=$(mktemp -d)
target/release/sph examples/sph/scenes/free_fall.toml --out "$sph_out" --no-plot
rm -rf "$sph_out"

step "command-line tool on the default system"
cargo run --release --quiet -p octocell-cli -- --demo
