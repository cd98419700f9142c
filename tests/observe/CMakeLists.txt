# Observers against hand-computed values on tiny scenes; their checkpoints against runs
# without one.
grainreel_add_test(observe_tests
  SOURCES WindowTest.cpp CracksTest.cpp ObserverStateTest.cpp CsvTest.cpp
  LIBS grainreel_observe
  LABEL unit)
