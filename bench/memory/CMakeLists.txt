# Opt-in bench (STYLE.md §14), never in ctest: the memory bandwidth the DEM passes stream against.
add_executable(bench_memory bench_memory.cpp)
target_link_libraries(bench_memory PRIVATE fb_engine fb_options)
