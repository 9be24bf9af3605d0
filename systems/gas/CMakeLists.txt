add_library(fb_gas STATIC gas_solver.cpp rows_avx512.cpp)
target_link_libraries(fb_gas PUBLIC fb_engine Eigen3::Eigen)
