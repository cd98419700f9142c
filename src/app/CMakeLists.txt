# The app layer: parse -> build -> wire -> run. Thin on purpose.
add_library(grainreel_app STATIC
  Bench.cpp
  Checkpoint.cpp
  Compare.cpp
  CurveDecimator.cpp
  Figures.cpp
  InitialStateCheck.cpp
  MovieScales.cpp
  Interrupts.cpp
  OutputFiles.cpp
  Pictures.cpp
  Processes.cpp
  Progress.cpp
  RelaxedState.cpp
  RunLock.cpp
  Timetable.cpp
  SceneBuilder.cpp
  SceneRunner.cpp
  Slurm.cpp
  Sweep.cpp
  Tradeoff.cpp
  Trajectories.cpp
)
target_include_directories(grainreel_app PUBLIC ${PROJECT_SOURCE_DIR}/src)
# The version, set once in project(): --version and the checkpoints' build identity.
target_compile_definitions(grainreel_app PUBLIC GRAINREEL_VERSION="${PROJECT_VERSION}")
target_link_libraries(grainreel_app PUBLIC grainreel_sim grainreel_observe grainreel_scene grainreel_render
  nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE tomlplusplus::tomlplusplus)

add_executable(grainreel main.cpp)
target_link_libraries(grainreel PRIVATE grainreel_app CLI11::CLI11)
install(TARGETS grainreel)
# build/bin/grainreel, the path the README uses.
set_target_properties(grainreel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
