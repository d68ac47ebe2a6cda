#!/usr/bin/env bash
# The test command of the README (and of CI): installs what is missing,
# builds in Release, runs the whole suite, installs the library and builds and
# runs examples/consumer against the installed package; then builds the suite
# again with AddressSanitizer and UndefinedBehaviorSanitizer and runs it once
# more; last, the fuzz targets (clang, libFuzzer) for FUZZ_SECONDS (25) each.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
"$root/tools/scripts/install_deps.sh"

echo "== Release build and tests" >&2
BUILD_DIR="$root/build" "$root/tools/scripts/build.sh"
(cd "$root/build" && ctest --output-on-failure -j"$(nproc)")

echo "== The installed package, used by another CMake project (examples/consumer)" >&2
prefix="$root/build/install"
consumer_build="$root/build/consumer"
rm -rf "$prefix" "$consumer_build"
cmake --install "$root/build" --prefix "$prefix" >/dev/null
cmake -S "$root/examples/consumer" -B "$consumer_build" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$consumer_build"
"$consumer_build/biped_consumer"

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build and tests" >&2
BUILD_DIR="$root/build-sanitize" "$root/tools/scripts/build.sh" -DBIPED_SANITIZE=ON \
  -DBIPED_BUILD_BENCHMARKS=OFF
(cd "$root/build-sanitize" && ASAN_OPTIONS=detect_leaks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j"$(nproc)")

echo "== Fuzz targets (libFuzzer, clang, ASan+UBSan), ${FUZZ_SECONDS:-25} s each on tests/fuzz/corpus" >&2
cmake -S "$root" -B "$root/build-fuzz" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ \
  -DBIPED_FUZZ=ON -DBIPED_BUILD_TESTS=OFF -DBIPED_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$root/build-fuzz" -j"$(nproc)" --target gait_reader_fuzzer flagfile_fuzzer
for target in gait_reader:gait flagfile:flagfile; do
  fuzzer="$root/build-fuzz/tests/fuzz/${target%%:*}_fuzzer"
  corpus="$root/tests/fuzz/corpus/${target##*:}"
  found="$root/build-fuzz/found-${target##*:}"  # new inputs go here, not into the repository
  mkdir -p "$found"
  (cd "$root/build-fuzz" && "$fuzzer" -max_total_time="${FUZZ_SECONDS:-25}" -rss_limit_mb=2048 \
     -print_final_stats=1 "$found" "$corpus" 2>&1 | tail -n 3)
done

