add_library(fb_coupling STATIC coupling.cpp drag_avx512.cpp)
target_link_libraries(fb_coupling PUBLIC fb_engine)
