#!/usr/bin/env bash
# CI steps of the C API (bindings/c): format and lint the crate, build libmcverify.so/.a in
# release, run the crate's Rust tests, then compile the C test programs against the static library
# and the C++ examples (bindings/c/examples/ and the one in bindings/c/README.md) against the
# shared one, with the machine's cc/c++, and run them all.
# Runs from the repository root; needs no network once the crates are fetched. After the root
# crate's release build it takes about a minute (the C crate and the three programs).
set -euo pipefail
cd "$(dirname "$0")/../.."

triple=$(rustc -vV | sed -n 's/^host: //p')
lib="target/$triple/release"  # .cargo/config.toml builds for the host triple, named
out="target/capi"
mkdir -p "$out"

# (Formatting and lints of the whole workspace are .ci/run's; run them here only when asked.)
if [ "${MCV_LINT:-0}" = 1 ]; then
    cargo fmt -p mcverify-c --check
    nice -n 10 cargo clippy -p mcverify-c --all-targets -- -D warnings
fi
nice -n 10 cargo build --release -p mcverify-c
nice -n 10 cargo test --release -p mcverify-c

# The system libraries Rust's standard library needs when linked statically, as
# `rustc --print native-static-libs` reports them for x86_64-unknown-linux-gnu.
native_libs=(-lgcc_s -lutil -lrt -lpthread -lm -ldl -lc)

echo "== C test (C99, static library)"
cc -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -Werror -pedantic -O2 \
    -I bindings/c/include bindings/c/tests/test_capi.c \
    "$lib/libmcverify.a" "${native_libs[@]}" -o "$out/test_capi"

echo "== C BSDF test (C99, static library)"
cc -std=c99 -D_POSIX_C_SOURCE=200809L -Wall -Wextra -Werror -pedantic -O2 \
    -I bindings/c/include bindings/c/tests/test_bsdf.c \
    "$lib/libmcverify.a" "${native_libs[@]}" -o "$out/test_bsdf"
"$out/test_capi"
"$out/test_bsdf"

echo "== C++ example (C++17, shared library)"
c++ -std=c++17 -Wall -Wextra -Werror -O2 -I bindings/c/include \
    bindings/c/examples/renderer_test.cpp \
    -L"$lib" -lmcverify -Wl,-rpath,"$PWD/$lib" -o "$out/renderer_test"
"$out/renderer_test"

echo "== C++ example of bindings/c/README.md (extracted, so the docs cannot rot)"
sed -n '/^```cpp$/,/^```$/p' bindings/c/README.md | sed '1d;$d' > "$out/readme_example.cpp"
test -s "$out/readme_example.cpp"
c++ -std=c++17 -Wall -Wextra -Werror -O2 -I bindings/c/include "$out/readme_example.cpp" \
    -L"$lib" -lmcverify -Wl,-rpath,"$PWD/$lib" -o "$out/readme_example"
"$out/readme_example"

echo "C API: all checks passed"
