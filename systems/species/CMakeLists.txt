# Gas species: transported mass fractions, mixture molar mass and Wilke viscosity, species table.
add_library(fb_species STATIC
  species_data.cpp
  species_transport.cpp
  face_row_avx512.cpp
  species_setup.cpp
)
target_link_libraries(fb_species PUBLIC fb_engine PRIVATE tomlplusplus::tomlplusplus)
