#!/usr/bin/env bash
# Installs what building and testing octocell needs on a fresh Debian machine: cmake (chemfiles'
# C++ core), valgrind (C tests), a C/C++ compiler, and the pinned cbindgen. Skips what is there.
set -euo pipefail
CBINDGEN_VERSION=0.29.4
need=()
for tool in cmake:cmake valgrind:valgrind cc:gcc c++:g++ python3:python3; do
    command -v "${tool%%:*}" >/dev/null 2>&1 || need+=("${tool##*:}")
done
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}"
fi
if [ "$(cbindgen --version 2>/dev/null)" != "cbindgen $CBINDGEN_VERSION" ]; then
    cargo install --locked cbindgen --version "$CBINDGEN_VERSION"
fi
