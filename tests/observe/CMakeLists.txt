# Observers against hand-computed values on tiny scenes.
grainreel_add_test(observe_tests
  SOURCES WindowTest.cpp CracksTest.cpp
  LIBS grainreel_observe
  LABEL unit)
