# Engine: collision-rule invariants, flights and predictions, queues, checkpoint streams, the
# internal-check macro, stall detection (unit); analytic cases, conservation and robustness runs
# of the engine, checkpoints that change nothing (analytic).
grainreel_add_test(sim_unit_tests
  SOURCES CollisionRuleTest.cpp FlightTest.cpp QueueTest.cpp PreparationTest.cpp BinaryStateTest.cpp CheckTest.cpp
          StallDetectorTest.cpp
  LIBS grainreel_sim
  LABEL unit)
grainreel_add_test(sim_engine_tests
  SOURCES EngineTest.cpp EngineInvariantsTest.cpp EngineStateTest.cpp
  LIBS grainreel_sim
  LABEL analytic)
# Validation against hard-disk gas theory (Henderson's equation of state, Enskog's collision
# frequency, the Maxwell distribution) and granular cooling theory (Haff's law, the two-temperature
# homogeneous cooling of rough discs, equipartition of perfectly rough ones): a tier of its own
# (ctest -L validate); the README's test command, which CI runs, runs every tier.
grainreel_add_test(sim_validation_tests
  SOURCES GasTheoryTest.cpp CoolingTheoryTest.cpp
  LIBS grainreel_sim grainreel_observe
  LABEL validate)
# Stability matrix at the parameters' extremes (restitution 0..1, friction up to 1e6, touching
# lattices, t_c = 0, 100 g, d from 1 um to 1 m, N from 0 to 10^5) and the classic inelastic
# collapse cases; runs in CI with -L stability, in well under three minutes on one core.
grainreel_add_test(sim_stability_tests
  SOURCES StabilityTest.cpp
  LIBS grainreel_sim
  LABEL stability)
# The look-ahead prefetch pipeline (sim/LookAhead.hpp) is still compiled in (GCC can silently drop it).
if(CMAKE_OBJDUMP AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_test(NAME sim_prefetch_pipeline_compiled
           COMMAND ${CMAKE_COMMAND} -DOBJDUMP=${CMAKE_OBJDUMP} -DLIBRARY=$<TARGET_FILE:grainreel_sim>
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/PrefetchesCompiled.cmake)
  set_tests_properties(sim_prefetch_pipeline_compiled PROPERTIES LABELS unit)
endif()
