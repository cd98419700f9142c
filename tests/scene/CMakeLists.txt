# Scene parser: schema, messages, --set overrides, resolved round trip (writes only to temp dirs).
grainreel_add_test(scene_tests
  SOURCES SceneParserTest.cpp
  LIBS grainreel_scene
  LABEL unit)
