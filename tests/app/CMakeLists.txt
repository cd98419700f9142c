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

# The render thread against the thread that feeds it, the signal watcher against a running
# engine (also run under ThreadSanitizer: scripts/test-sanitizers.sh, label threads).
grainreel_add_test(app_thread_tests
  SOURCES PictureWriterTest.cpp InterruptsTest.cpp
  LIBS grainreel_app
  LABEL threads)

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

# A disk that fills mid-sweep: a 3 MB tmpfs in a mount namespace of its own (root, or a user
# namespace), the failed runs named, nothing half-written, the sweep resumed once there is room
# (about 30 s on 2 cores).
add_test(NAME SweepDiskFull.FailedRunsSayWhyAndResumeOnceThereIsRoom
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/disk_full_sweep_test.sh $<TARGET_FILE:grainreel>
          ${PROJECT_SOURCE_DIR}/examples/paper/fig1b.toml)
set_tests_properties(SweepDiskFull.FailedRunsSayWhyAndResumeOnceThereIsRoom PROPERTIES
  LABELS regression
  TIMEOUT 300)

# Golden images of the keys, markers and edges the pictures add (tests/golden/README.md).
grainreel_add_test(app_picture_gl_tests
  SOURCES PicturesGoldenTest.cpp
  LIBS grainreel_app
  LABEL gl)
target_include_directories(app_picture_gl_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/render)
target_compile_definitions(app_picture_gl_tests PRIVATE
  GRAINREEL_GOLDEN_FAILURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/golden-failures")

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
