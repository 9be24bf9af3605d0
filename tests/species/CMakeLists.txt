fb_add_test(test_species LABELS physics unit determinism
  SOURCES test_species_transport.cpp test_species_mixture.cpp test_species_inlet.cpp
  LIBS fb_species fb_gas fb_coupling fb_integration)
