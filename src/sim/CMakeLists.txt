# The engine: particles, event queue, flights, the collision rule (Eq. 1-3), walls, preparation.
add_library(grainreel_sim STATIC
  CollisionRule.cpp
  Engine.cpp
  Preparation.cpp
)
target_include_directories(grainreel_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(grainreel_sim PUBLIC Eigen3::Eigen)
