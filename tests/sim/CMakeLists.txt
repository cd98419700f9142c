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
# Validation against hard-disk gas theory (Henderson's equation of state, Enskog's collision
# frequency, the Maxwell distribution); outside the quick tiers, run by CI with -L validate.
grainreel_add_test(sim_validation_tests
  SOURCES GasTheoryTest.cpp
  LIBS grainreel_sim grainreel_observe
  LABEL validate)
