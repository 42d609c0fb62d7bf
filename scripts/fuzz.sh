#!/usr/bin/env bash
# Builds the libFuzzer harnesses (tests/fuzz/libfuzzer: job files, capture manifests, tile
# blocks, store manifests, frame images) with clang under ASan + UBSan into build-fuzz,
# runs each for SECONDS (default 30) from a copy of its seed corpus (tests/fuzz/corpus),
# and fails on any crash, hang, out-of-memory or sanitizer report, whose input is kept in
# build-fuzz/findings. Prints what each target ran. scripts/test.sh calls it.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(job capture tile manifest image)

./scripts/install-deps.sh
if [ ! -f build-fuzz/build.ninja ]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHV_LIBFUZZER=ON
fi
cmake --build build-fuzz --target hv_fuzz_all --parallel "$(nproc)"

mkdir -p build-fuzz/findings
failed=0
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t
  rm -rf "$work" && mkdir -p "$work" && cp tests/fuzz/corpus/"$t"/* "$work"/
  log=build-fuzz/fuzz-$t.log
  # Leak checks off, per input and at exit: OpenImageIO's and OpenVDB's process-wide caches read as leaks.
  if ASAN_OPTIONS=detect_leaks=0 ./build-fuzz/tests/fuzz/libfuzzer/hv_fuzz_"$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2560 \
       -max_len=65536 -detect_leaks=0 -print_final_stats=1 -artifact_prefix=build-fuzz/findings/"$t"- \
       "$work" >"$log" 2>&1; then
    echo "fuzz $t: $(grep -o 'number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') inputs in ${seconds} s," \
         "$(ls "$work" | wc -l) in its corpus, 0 crashes"
  else
    failed=1
    echo "fuzz $t: FAILED, input kept in build-fuzz/findings (log: $log):" >&2
    grep -E "ERROR|SUMMARY|runtime error" "$log" | head -5 >&2 || tail -20 "$log" >&2
  fi
done
exit $failed
