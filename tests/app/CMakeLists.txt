# The application: runScene's outputs, their consistency, determinism and physical sanity on a
# reduced falling pile; bad inputs; the grainreel command line (run as a process).
grainreel_add_test(app_tests
  SOURCES RunSceneTest.cpp
  LIBS grainreel_app
  LABEL regression)
target_compile_definitions(app_tests PRIVATE GRAINREEL_BINARY="$<TARGET_FILE:grainreel>")
add_dependencies(app_tests grainreel)
