# Golden images of synthetic frames, the comparator, colour maps and PNG (label gl); video (label video).
grainreel_add_test(render_gl_tests
  SOURCES RendererTest.cpp ImageTest.cpp PlotTest.cpp HeatMapTest.cpp
  LIBS grainreel_render
  LABEL gl)
# A failing golden test writes <name>-actual.png and <name>-diff.png here (and prints the paths).
# GRAINREEL_UPDATE_GOLDENS=1 makes the tests write tests/golden/*.png instead: see
# tests/golden/README.md.
target_compile_definitions(render_gl_tests PRIVATE
  GRAINREEL_GOLDEN_FAILURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/golden-failures")
grainreel_add_test(render_video_tests
  SOURCES VideoTest.cpp
  LIBS grainreel_render
  LABEL video)
