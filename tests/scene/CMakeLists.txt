# Scene parser: schema, messages, --set overrides, resolved round trip, the limits on what reaches
# toml++ and shortened runs (writes only to temp dirs).
grainreel_add_test(scene_tests
  SOURCES SceneParserTest.cpp SceneInputTest.cpp SchemaTest.cpp
  LIBS grainreel_scene
  LABEL unit)
# Thousands of generated bad scenes through the parser in-process: each must end in a SceneError
# that names its place, or in a valid scene (label fuzz; part of the default run, a few seconds).
grainreel_add_test(scene_fuzz_tests
  SOURCES SceneFuzzTest.cpp
  LIBS grainreel_scene
  LABEL fuzz)
# docs/scene.md's key tables are what `grainreel schema` writes from the schema table
# (CONTRIBUTING.md: regenerate them with --update-docs).
add_test(NAME SchemaDocs COMMAND grainreel schema --check-docs ${PROJECT_SOURCE_DIR}/docs/scene.md)
# Through the CLI, as the other whole-program tests: regression (the sanitizer tiers build no CLI).
set_tests_properties(SchemaDocs PROPERTIES LABELS regression)
