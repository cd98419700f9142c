# The engine: particles, event queue, flights, the collision rule (Eq. 1-3), walls, preparation.
add_library(grainreel_sim STATIC
  CellGrid.cpp
  CollisionRule.cpp
  Engine.cpp
  EngineInvariants.cpp
  EngineSetup.cpp
  EngineState.cpp
  EngineViews.cpp
  Preparation.cpp
  StallDetector.cpp
)
target_include_directories(grainreel_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(grainreel_sim PUBLIC Eigen3::Eigen)
# The pair loop of the neighbour scan vectorises only if sqrt needs no errno and floating-point
# operations may be computed speculatively (Engine.cpp, scanNeighbours). Neither changes a
# single result: the engine never reads errno nor enables floating-point traps.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(grainreel_sim PRIVATE -fno-math-errno -fno-trapping-math)
endif()
