millsound_add_test(kernels_tests
  SOURCES test_laws.cpp test_normal_impact.cpp test_impacts.cpp test_neighbours.cpp test_engine.cpp test_event_switch.cpp test_mindlin_deresiewicz.cpp
  LIBS millsound::kernels)
