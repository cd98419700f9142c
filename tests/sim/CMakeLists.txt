# Engine: collision-rule invariants, flights and predictions, queues (unit); analytic cases,
# conservation and robustness runs of the engine (analytic).
grainreel_add_test(sim_unit_tests
  SOURCES CollisionRuleTest.cpp FlightTest.cpp QueueTest.cpp PreparationTest.cpp
  LIBS grainreel_sim
  LABEL unit)
grainreel_add_test(sim_engine_tests
  SOURCES EngineTest.cpp
  LIBS grainreel_sim
  LABEL analytic)
