fb_add_test(gas_unit LABELS unit SOURCES test_boundary.cpp test_drag_kernel.cpp test_drag_laws.cpp test_gas_kernel.cpp test_mapping.cpp
            LIBS fb_gas fb_coupling fb_integration)
fb_add_test(gas_physics LABELS physics determinism SOURCES test_gas_flow.cpp test_coupled.cpp
            LIBS fb_gas fb_coupling fb_integration)
