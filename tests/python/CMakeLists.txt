# pytest under Debian's interpreter (CMake's Python_EXECUTABLE), with the module of this build tree
# and the grainreel binary. One ctest entry per test file, so ctest -j spreads them.
function(grainreel_add_pytest name file)
  add_test(NAME ${name}
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  set_tests_properties(${name} PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=${GRAINREEL_PYTHON_DIR};GRAINREEL_BINARY=$<TARGET_FILE:grainreel>;PYTHONDONTWRITEBYTECODE=1")
endfunction()

grainreel_add_pytest(python_trajectory_readers test_trajectory_readers.py)
grainreel_add_pytest(python_module test_module.py)
