# The application: runScene's outputs, their consistency, determinism and physical sanity on a
# reduced falling pile; bad inputs; the grainreel command line (run as a process).
grainreel_add_test(app_tests
  SOURCES RunSceneTest.cpp ValidationTest.cpp
  LIBS grainreel_app
  LABEL regression)
target_compile_definitions(app_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_tests grainreel)

# The pictures' layout, without running a scene.
grainreel_add_test(app_picture_tests
  SOURCES PicturesTest.cpp
  LIBS grainreel_app
  LABEL unit)

# The figures' plot-resolution reduction of long curves.
grainreel_add_test(app_figure_tests
  SOURCES CurveDecimatorTest.cpp
  LIBS grainreel_app
  LABEL unit)

# The output folder: its lock, manifest, atomic writes and clean-up of earlier runs.
grainreel_add_test(app_output_tests
  SOURCES OutputFilesTest.cpp
  LIBS grainreel_app
  LABEL unit)

# The grainreel command's exit statuses, usage lines and warnings (runs the binary only).
grainreel_add_test(app_cli_tests
  SOURCES CliTest.cpp
  LABEL regression)
target_compile_definitions(app_cli_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_cli_tests grainreel)

# Checkpoints and resume, signals: the grainreel command killed, stopped and resumed.
grainreel_add_test(app_checkpoint_tests
  SOURCES CheckpointTest.cpp
  LIBS grainreel_render
  LABEL regression)
target_compile_definitions(app_checkpoint_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_checkpoint_tests grainreel)

# Hundreds of generated bad start files beside a small scene, and the expensive scenes of
# docs/scene.md's limits, through parseSceneFile and initialState in-process: each must end in a
# located error or a valid initial state, quickly (label fuzz; no GL needed, a few seconds).
grainreel_add_test(app_start_fuzz_tests
  SOURCES StartFileFuzzTest.cpp ExpensiveInputTest.cpp
  LIBS grainreel_app
  LABEL fuzz)

# grainreel sweep on this machine's cores: runs, the table, resume, bad points (runs the binary).
grainreel_add_test(app_sweep_tests
  SOURCES SweepTest.cpp
  LIBS grainreel_app
  LABEL regression)
target_compile_definitions(app_sweep_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_sweep_tests grainreel)

# scripts/reproduce.sh on shortened paper scenes (one seed, 20 ms, a short relaxation) into a
# copy of docs/reproduction.md: every generated block is filled and the page's prose kept; a page
# without the markers is refused. The full generation (8 seeds, 0.1 s) is too slow for CI.
add_test(NAME ReproduceScript.FillsEveryMarkedTable
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_test.sh $<TARGET_FILE:grainreel> ${PROJECT_SOURCE_DIR})
set_tests_properties(ReproduceScript.FillsEveryMarkedTable PROPERTIES LABELS regression TIMEOUT 300)
