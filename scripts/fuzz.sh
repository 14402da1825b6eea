#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang, AddressSanitizer +
# UndefinedBehaviorSanitizer) and runs each for SECONDS (default 60):
#   fuzz_gltf  the glTF loader, seeded with ../shared/models, ../shared/invalid and
#              tests/regressions/gltf;
#   fuzz_draw  a full filter render of arbitrary geometry and parameters.
# A crash, sanitizer report, timeout or memory blow-up stops the target and leaves its
# input in fuzz/crashes/; copy it to tests/regressions/<target>/ so the test suite keeps it.
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
cmake --preset fuzz > /dev/null
cmake --build build-fuzz
mkdir -p build-fuzz/corpus/gltf build-fuzz/corpus/draw fuzz/crashes
gltf_seeds=()
for d in ../shared/models ../shared/invalid tests/regressions/gltf; do
  if [ -d "$d" ]; then gltf_seeds+=("$d"); fi
done
draw_seeds=()
if [ -d tests/regressions/draw ]; then draw_seeds+=(tests/regressions/draw); fi
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp"
common=(-max_total_time="$secs" -timeout=10 -rss_limit_mb=4096 -artifact_prefix=fuzz/crashes/ -print_final_stats=1)
status=0
echo "fuzz: fuzz_gltf for ${secs} s"
build-fuzz/fuzz/fuzz_gltf "${common[@]}" -max_len=65536 build-fuzz/corpus/gltf "${gltf_seeds[@]}" 2>&1 | grep -E "^(#|Done|stat::|==|SUMMARY|INFO: (Seed|Loaded))" | tail -8 || status=1
echo "fuzz: fuzz_draw for ${secs} s"
build-fuzz/fuzz/fuzz_draw "${common[@]}" -max_len=8192 build-fuzz/corpus/draw "${draw_seeds[@]}" 2>&1 | grep -E "^(#|Done|stat::|==|SUMMARY)" | tail -8 || status=1
if compgen -G "fuzz/crashes/*" > /dev/null; then
  echo "fuzz: inputs that failed are in fuzz/crashes/"
  ls -l fuzz/crashes/
  exit 1
fi
exit "$status"
