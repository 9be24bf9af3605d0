add_library(fb_integration STATIC kick_kernel.cpp)
target_link_libraries(fb_integration PUBLIC fb_engine)
