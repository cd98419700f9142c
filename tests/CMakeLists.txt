include(GoogleTest)

# One test binary per module; labels follow STYLE.md's tiers (unit, analytic, regression).
function(grainreel_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    GRAINREEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABEL}" DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(sim)
add_subdirectory(observe)
add_subdirectory(scene)
add_subdirectory(app)
add_subdirectory(render)
add_subdirectory(slurm)

# Python tests (pytest, label python): the trajectories through their real readers and the module.
if(GRAINREEL_PYTHON_FOUND)
  add_subdirectory(python)
endif()

# The C++ sources laid out as .clang-format says, so that layout never drifts into a change.
add_test(NAME Format.SourcesFollowClangFormat COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
set_tests_properties(Format.SourcesFollowClangFormat PROPERTIES LABELS regression TIMEOUT 300)
