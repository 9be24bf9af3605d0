# Soft-sphere DEM (SPEC.md §2 "Particles"): contact laws, contact loops, neighbour search, safety.
add_library(fb_dem STATIC contacts_avx512.cpp lammps_data.cpp neighbor_avx512.cpp neighbor_search.cpp
            setup.cpp)
target_link_libraries(fb_dem PUBLIC fb_engine)
