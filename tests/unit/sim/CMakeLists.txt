ff_add_test(NAME sim_tests LABELS unit
  SOURCES
    test_robots.cpp
    test_floating_base.cpp
    test_plant.cpp
    test_plant_friction.cpp
  LIBS ff_sim)
