add_library(grainreel_scene STATIC
  SceneParser.cpp
  Schema.cpp
  TomlText.cpp
)
target_include_directories(grainreel_scene PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(grainreel_scene PRIVATE tomlplusplus::tomlplusplus)
