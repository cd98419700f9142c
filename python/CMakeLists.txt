# The Python module grainreel: a pybind11 extension (_grainreel) over the app layer and a small
# pure-Python package around it. Built into build/python/ (importable with PYTHONPATH there) and
# installed into the interpreter's site-packages by cmake --install.
pybind11_add_module(_grainreel module.cpp)
target_link_libraries(_grainreel PRIVATE grainreel_run)
include(GNUInstallDirs)
target_compile_definitions(_grainreel PRIVATE GRAINREEL_BUILD_BINARY="$<TARGET_FILE:grainreel>"
  GRAINREEL_INSTALLED_BINARY="${CMAKE_INSTALL_FULL_BINDIR}/grainreel")
set_target_properties(_grainreel PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${GRAINREEL_PYTHON_DIR}/grainreel)
configure_file(grainreel/__init__.py ${GRAINREEL_PYTHON_DIR}/grainreel/__init__.py COPYONLY)

install(TARGETS _grainreel LIBRARY DESTINATION ${GRAINREEL_PYTHON_SITE}/grainreel)
install(FILES grainreel/__init__.py DESTINATION ${GRAINREEL_PYTHON_SITE}/grainreel)
