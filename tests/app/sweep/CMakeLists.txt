# Many runs (src/app/sweep/): grainreel sweep on this machine's cores, and a disk that fills.

# grainreel sweep on this machine's cores: runs, the table, resume, bad points (runs the binary).
grainreel_add_test(app_sweep_tests
  SOURCES SweepTest.cpp
  LIBS grainreel_sweep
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
