#!/usr/bin/env bash
# Builds the unit and fuzz tests with AddressSanitizer and UndefinedBehaviorSanitizer in
# build-asan/ and runs them: ctest -L 'fuzz|unit'. Only the targets of those labels that need no
# GL context are built (engine, observers, scene parser, and the start-file fuzz tests, which
# link the app library but draw nothing), which keeps the build to a few minutes on two cores;
# the GL, video and other app tests are left out (their NOT_BUILT placeholders carry no label,
# so the label filter skips them). Any report fails the run: ASan aborts on its first error and
# undefined behaviour is built not to recover. Run from anywhere; extra arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."

generator=()
if command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B build-asan "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DGRAINREEL_SANITIZE=address,undefined
cmake --build build-asan -j2 --target sim_unit_tests observe_tests scene_tests scene_fuzz_tests \
      app_start_fuzz_tests

# halt_on_error and print_stacktrace: the first report ends the test with a stack to read.
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=0:halt_on_error=1:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# The prefetch check counts instructions of the optimised engine, which instrumentation changes
# (12 prefetches instead of 29 with GCC 12): it checks the release build, not this one.
ctest --test-dir build-asan -L 'fuzz|unit' -E '^sim_prefetch_pipeline_compiled$' --output-on-failure -j2 "$@"
