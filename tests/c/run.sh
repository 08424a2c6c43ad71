#!/usr/bin/env bash
# Builds the C library, checks that the header compiles as C99 and C++ with every warning an
# error, and runs the C tests and the C example under AddressSanitizer (static library) and
# valgrind (shared library), failing on any error or leak.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=tests/c/build
mkdir -p "$out"
cargo build --release -p octocell-c
lib=target/release
warn=(-Wall -Wextra -Werror -pedantic -Iinclude)

cc -std=c99 "${warn[@]}" -fsyntax-only -x c include/octocell.h
c++ -std=c++11 "${warn[@]}" tests/c/header.cpp -L"$lib" -l:liboctocell.a -lpthread -ldl -lm -o "$out/header_cpp"
"$out/header_cpp"

for prog in tests/c/test_capi.c examples/c/quickstart.c; do
    name=$(basename "$prog" .c)
    # AddressSanitizer, with LeakSanitizer, on the static library.
    cc -std=c99 "${warn[@]}" -g -fsanitize=address -fno-omit-frame-pointer "$prog" \
        "$lib/liboctocell.a" -lpthread -ldl -lm -o "$out/${name}_asan"
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 "$out/${name}_asan" > "$out/${name}_asan.txt"
    # valgrind on the shared library.
    cc -std=c99 "${warn[@]}" -g "$prog" -L"$lib" -loctocell -lm -Wl,-rpath,"$PWD/$lib" -o "$out/${name}_so"
    valgrind -q --error-exitcode=1 --leak-check=full --show-possibly-lost=no --errors-for-leak-kinds=definite,indirect \
        "$out/${name}_so" > "$out/${name}_valgrind.txt"
    tail -n 1 "$out/${name}_asan.txt"
done
