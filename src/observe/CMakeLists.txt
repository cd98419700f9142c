# Observers: read-only views of the engine, built only when an output needs them.
add_library(grainreel_observe STATIC
  CollisionWindow.cpp
  Csv.cpp
  Cracks.cpp
  Profiles.cpp
  TimeSeries.cpp
)
target_include_directories(grainreel_observe PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(grainreel_observe PUBLIC grainreel_sim)
