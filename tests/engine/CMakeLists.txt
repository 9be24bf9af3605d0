fb_add_test(test_engine_unit LABELS unit
  SOURCES test_hazards.cpp test_entity_set.cpp test_view.cpp test_params.cpp test_schedule.cpp
          test_simd_kernel.cpp test_verlet_subcycle.cpp
  LIBS fb_engine)
fb_add_test(test_engine_scene LABELS physics determinism
  SOURCES test_free_fall.cpp test_checkpoint.cpp test_determinism.cpp test_deferred_kick.cpp
  LIBS fb_scenarios)
