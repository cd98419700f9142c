# Scene parser: schema, messages, --set overrides, resolved round trip, the limits on what reaches
# toml++ and shortened runs (writes only to temp dirs).
grainreel_add_test(scene_tests
  SOURCES SceneParserTest.cpp SceneInputTest.cpp
  LIBS grainreel_scene
  LABEL unit)
