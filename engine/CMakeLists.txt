add_library(fb_engine STATIC
  resource_id.cpp
  entity_set.cpp
  hazards.cpp
  schedule.cpp
  params.cpp
  checkpoint.cpp
  simulation.cpp
  simd_kernel.cpp
  io/csv.cpp
  io/vtk.cpp
  io/png.cpp
  io/plot.cpp
)
target_link_libraries(fb_engine PUBLIC fb_components fb_options TBB::tbb spdlog::spdlog PNG::PNG PRIVATE tomlplusplus::tomlplusplus)
