# What every tool shares (signals, the output folder) and the grainreel command line; a run's
# tests in run/, many runs' in sweep/ (the layout of src/app).

# The render thread against the thread that feeds it, the signal watcher against a running
# engine (also run under ThreadSanitizer: scripts/test-sanitizers.sh, label threads).
grainreel_add_test(app_thread_tests
  SOURCES run/PictureWriterTest.cpp InterruptsTest.cpp
  LIBS grainreel_run
  LABEL threads)

# The output folder: its lock, manifest, atomic writes and clean-up of earlier runs.
grainreel_add_test(app_output_tests
  SOURCES OutputFilesTest.cpp
  LIBS grainreel_app_shared
  LABEL unit)

# The grainreel command's exit statuses, usage lines and warnings (runs the binary only).
grainreel_add_test(app_cli_tests
  SOURCES CliTest.cpp
  LABEL regression)
target_compile_definitions(app_cli_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_cli_tests grainreel)

# scripts/reproduce.sh on shortened scenes (one seed, 20 ms, a short relaxation) into a copy of
# docs/reproduction.md: the paper scenes' blocks, then the two crack maps' (--maps-only); each
# fills its blocks and keeps the page's prose and the other blocks; a page without the markers
# is refused. The full generation (8 seeds, 0.1 s, the maps' 384 runs) is too slow for CI.
add_test(NAME ReproduceScript.FillsEveryMarkedTable
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_test.sh $<TARGET_FILE:grainreel> ${PROJECT_SOURCE_DIR} paper)
add_test(NAME ReproduceScript.FillsTheCrackMapTables
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_test.sh $<TARGET_FILE:grainreel> ${PROJECT_SOURCE_DIR} maps)
set_tests_properties(ReproduceScript.FillsEveryMarkedTable ReproduceScript.FillsTheCrackMapTables
                     PROPERTIES LABELS regression TIMEOUT 600)

add_subdirectory(run)
add_subdirectory(sweep)
