# Test tiers are CTest labels (STYLE.md §13): unit, physics, regression, scenario, determinism.
# fb_add_test(<name> LABELS <label...> SOURCES <files...> LIBS <targets...>)
#
# Prepared beds (prepare.cache=auto) go to a cache of the test run's own, emptied at its start, so
# a test never reuses a bed settled by older code or by a user's runs (~/.cache/fluidbed).
# fb_add_test does it for its test; a folder that calls add_test itself ends with
# fb_use_test_cache(), which does it for every test of that folder.
set(fb_test_cache ${CMAKE_BINARY_DIR}/test-cache)
add_test(NAME prepare_cache_clear COMMAND ${CMAKE_COMMAND} -E rm -rf ${fb_test_cache})
set_tests_properties(prepare_cache_clear PROPERTIES
  LABELS "unit;physics;scenario;determinism;regression" FIXTURES_SETUP fb_test_cache)
function(fb_use_test_cache)
  get_property(tests DIRECTORY PROPERTY TESTS)
  foreach(t IN LISTS tests)
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT FLUIDBED_CACHE=${fb_test_cache})
    set_property(TEST ${t} APPEND PROPERTY FIXTURES_REQUIRED fb_test_cache)
  endforeach()
endfunction()
function(fb_add_test name)
  cmake_parse_arguments(T "" "" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${PROJECT_SOURCE_DIR}/tests/doctest_main.cpp ${T_SOURCES})
  target_link_libraries(${name} PRIVATE doctest::doctest fb_options ${T_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}"
    ENVIRONMENT FLUIDBED_CACHE=${fb_test_cache} FIXTURES_REQUIRED fb_test_cache)
endfunction()

file(GLOB fb_test_suites LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *)
foreach(suite IN LISTS fb_test_suites)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${suite} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()

