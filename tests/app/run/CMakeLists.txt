# A run of a scene (src/app/run/): its outputs, pictures, figures, checkpoints and bad input.

# The application: runScene's outputs, their consistency, determinism and physical sanity on a
# reduced falling pile; bad inputs; the grainreel command line (run as a process).
grainreel_add_test(app_tests
  SOURCES RunSceneTest.cpp ValidationTest.cpp
  LIBS grainreel_run
  LABEL regression)
target_compile_definitions(app_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_tests grainreel)

# The pictures' layout, without running a scene.
grainreel_add_test(app_picture_tests
  SOURCES PicturesTest.cpp
  LIBS grainreel_run
  LABEL unit)

# The figures' plot-resolution reduction of long curves.
grainreel_add_test(app_figure_tests
  SOURCES CurveDecimatorTest.cpp
  LIBS grainreel_run
  LABEL unit)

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
  LIBS grainreel_run
  LABEL fuzz)

# Golden images of the keys, markers and edges the pictures add (tests/golden/README.md).
grainreel_add_test(app_picture_gl_tests
  SOURCES PicturesGoldenTest.cpp
  LIBS grainreel_run
  LABEL gl)
target_include_directories(app_picture_gl_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/render)
target_compile_definitions(app_picture_gl_tests PRIVATE
  GRAINREEL_GOLDEN_FAILURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/golden-failures")
