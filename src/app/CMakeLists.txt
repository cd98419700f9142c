# The app layer, by tool: run/ (a scene, parse -> build -> wire -> run), sweep/ (many runs:
# sweeps, trade-off studies, Slurm), bench/ (engine speed, image comparison), and here what
# every tool shares (output files, the run lock, signals, progress) and the command line.
# Dependencies point one way: sweep and bench use run; run uses only the shared part.
add_library(grainreel_app_shared STATIC
  Interrupts.cpp
  OutputFiles.cpp
  Progress.cpp
  RunLock.cpp
)
target_include_directories(grainreel_app_shared PUBLIC ${PROJECT_SOURCE_DIR}/src)
# The version, set once in project(): --version and the checkpoints' build identity.
target_compile_definitions(grainreel_app_shared PUBLIC GRAINREEL_VERSION="${PROJECT_VERSION}")
target_link_libraries(grainreel_app_shared PUBLIC nlohmann_json::nlohmann_json Threads::Threads)

add_library(grainreel_run STATIC
  run/Checkpoint.cpp
  run/CurveDecimator.cpp
  run/Figures.cpp
  run/InitialStateCheck.cpp
  run/MovieScales.cpp
  run/Pictures.cpp
  run/RelaxedState.cpp
  run/SceneBuilder.cpp
  run/SceneRunner.cpp
  run/Timetable.cpp
  run/Trajectories.cpp
)
target_link_libraries(grainreel_run PUBLIC grainreel_app_shared grainreel_sim grainreel_observe grainreel_scene
  grainreel_render PRIVATE tomlplusplus::tomlplusplus)

add_library(grainreel_sweep STATIC
  sweep/Processes.cpp
  sweep/Slurm.cpp
  sweep/Sweep.cpp
  sweep/Tradeoff.cpp
)
target_link_libraries(grainreel_sweep PUBLIC grainreel_run PRIVATE tomlplusplus::tomlplusplus)

add_library(grainreel_bench STATIC
  bench/Bench.cpp
  bench/Compare.cpp
)
target_link_libraries(grainreel_bench PUBLIC grainreel_run)

# Every tool, for the command and the tests that drive it.
add_library(grainreel_app INTERFACE)
target_link_libraries(grainreel_app INTERFACE grainreel_run grainreel_sweep grainreel_bench)

add_executable(grainreel main.cpp)
target_link_libraries(grainreel PRIVATE grainreel_app CLI11::CLI11)
install(TARGETS grainreel)
# build/bin/grainreel, the path the README uses.
set_target_properties(grainreel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
