#!/usr/bin/env bash
# Builds the C library on its own (so that no feature of another workspace member, chemfiles
# above all, reaches it), checks that it holds no chemfiles and needs no libstdc++, checks that
# the header compiles as C99 and C++ with every warning an error, and runs the C tests and the
# C example under AddressSanitizer with UBSan (static library) and valgrind (shared library),
# the out-of-memory test under a lowered `ulimit -v`, and a time-bounded fuzz of the ABI under
# AddressSanitizer and UBSan (C_FUZZ_SECONDS, default 60), and 8 threads at once under
# ThreadSanitizer, failing on any error, leak or race.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=tests/c/build
mkdir -p "$out"
cargo build --release -p octocell-c
lib=target/release
warn=(-Wall -Wextra -Werror -pedantic -Iinclude)
sanitize=(-g -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

if nm "$lib/liboctocell.so" | grep -q chfl_ || ldd "$lib/liboctocell.so" | grep -q libstdc++; then
    echo "liboctocell.so contains chemfiles or needs libstdc++" >&2
    exit 1
fi
echo "liboctocell.so: $(( $(stat -c %s "$lib/liboctocell.so") / 1000000 )) MB, no chemfiles, no libstdc++"

cc -std=c99 "${warn[@]}" -fsyntax-only -x c include/octocell.h
c++ -std=c++11 "${warn[@]}" tests/c/header.cpp -L"$lib" -l:liboctocell.a -lpthread -ldl -lm -o "$out/header_cpp"
"$out/header_cpp"

for prog in tests/c/test_capi.c tests/c/test_adversarial.c tests/c/test_cutoffs.c examples/c/quickstart.c; do
    name=$(basename "$prog" .c)
    # AddressSanitizer with LeakSanitizer, and UBSan, on the static library.
    cc -std=c99 "${warn[@]}" "${sanitize[@]}" "$prog" "$lib/liboctocell.a" -lpthread -ldl -lm -o "$out/${name}_asan"
    "$out/${name}_asan" > "$out/${name}_asan.txt"
    # valgrind on the shared library.
    cc -std=c99 "${warn[@]}" -g "$prog" -L"$lib" -loctocell -lm -Wl,-rpath,"$PWD/$lib" -o "$out/${name}_so"
    valgrind -q --error-exitcode=1 --leak-check=full --show-possibly-lost=no --errors-for-leak-kinds=definite,indirect \
        "$out/${name}_so" > "$out/${name}_valgrind.txt"
    tail -n 1 "$out/${name}_asan.txt"
done

# Out of memory: a status, then a working call. No sanitizer: they reserve terabytes.
cc -std=c99 "${warn[@]}" -O1 tests/c/test_oom.c "$lib/liboctocell.a" -lpthread -ldl -lm -o "$out/test_oom"
(ulimit -v 1500000; "$out/test_oom")

cc -std=c99 "${warn[@]}" -O1 "${sanitize[@]}" tests/c/fuzz_capi.c "$lib/liboctocell.a" -lpthread -ldl -lm -o "$out/fuzz_capi"
"$out/fuzz_capi" "${C_FUZZ_SECONDS:-60}"

# Thread safety, as the header states it: 8 threads calling at once on separate lists, under
# ThreadSanitizer. The library is built with -Zsanitizer=thread (nightly, its standard library
# rebuilt with it) and the program linked with Rust's TSan runtime: gcc's lacks entry points
# that nightly's LLVM emits.
tsan_target=target/tsan
RUSTFLAGS="-Zsanitizer=thread" cargo +nightly build -q -Zbuild-std --target x86_64-unknown-linux-gnu --release \
    -p octocell-c --target-dir "$tsan_target"
tsan_rt=$(rustc +nightly --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/lib/librustc-nightly_rt.tsan.a
cc -std=c99 "${warn[@]}" -g -O1 -fsanitize=thread -c tests/c/test_threads.c -o "$out/test_threads.o"
c++ "$out/test_threads.o" "$tsan_target/x86_64-unknown-linux-gnu/release/liboctocell.a" \
    -Wl,--whole-archive "$tsan_rt" -Wl,--no-whole-archive -lpthread -ldl -lm -o "$out/test_threads_tsan"
TSAN_OPTIONS=halt_on_error=1:exitcode=66 "$out/test_threads_tsan"
