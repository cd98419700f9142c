#!/usr/bin/env bash
# The sanitizer tiers (CMakePresets.json), each in a build folder of its own:
#  - asan-ubsan (build-asan/): AddressSanitizer and UndefinedBehaviorSanitizer on the unit,
#    analytic and fuzz tiers (ctest -L 'unit|analytic|fuzz'). Only those tiers' targets are built,
#    which keeps the build to a few minutes on two cores; the other tests' NOT_BUILT placeholders
#    carry no label, so the label filter skips them.
#  - tsan (build-tsan/): ThreadSanitizer on the tests of the threads (ctest -L threads): the
#    render thread and the thread that feeds it, the signal watcher and a running engine.
# Any report fails the run: ASan aborts on its first error, undefined behaviour is built not to
# recover, and TSan exits non-zero on a report. Run from anywhere; arguments: the tiers to run
# (default: both), e.g. scripts/test-sanitizers.sh tsan.
set -euo pipefail
cd "$(dirname "$0")/.."
tiers=("$@")
[ ${#tiers[@]} -gt 0 ] || tiers=(asan-ubsan tsan)

for tier in "${tiers[@]}"; do
  case $tier in
    asan-ubsan)
      cmake --preset asan-ubsan >/dev/null
      cmake --build build-asan -j2 --target sim_unit_tests sim_engine_tests observe_tests scene_tests scene_fuzz_tests \
            app_start_fuzz_tests app_picture_tests app_figure_tests app_output_tests
      # The prefetch check counts instructions of the optimised engine, which instrumentation
      # changes (12 prefetches instead of 29 with GCC 12): it checks the release build, not this one.
      # halt_on_error and print_stacktrace: the first report ends the test with a stack to read.
      # Mesa's software rasteriser keeps allocations until exit, which LeakSanitizer reports as
      # leaks from inside libGL/libOSMesa: suppressed by library (scripts/lsan-mesa.supp), ours not.
      ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=0:halt_on_error=1:detect_leaks=1}" \
      LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan-mesa.supp:print_suppressions=0}" \
      UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}" \
        ctest --test-dir build-asan -L 'unit|analytic|fuzz' -E '^sim_prefetch_pipeline_compiled$' --output-on-failure -j2
      ;;
    tsan)
      cmake --preset tsan >/dev/null
      cmake --build build-tsan -j2 --target app_thread_tests
      # LP_NUM_THREADS=0: Mesa's llvmpipe rasterises on the calling thread. Its worker threads
      # synchronise in code TSan cannot see (uninstrumented libOSMesa), which it reports as races.
      LP_NUM_THREADS=0 TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}" \
        ctest --test-dir build-tsan -L threads --output-on-failure -j2
      ;;
    *) echo "test-sanitizers.sh: unknown tier '$tier' (allowed: asan-ubsan, tsan)" >&2; exit 2 ;;
  esac
done
