# An interrupted prepare continues where it stopped: a bubble smoke case whose settling (0.15 s of
# DEM, several seconds) gets Ctrl-C after 2 s must keep its progress beside the cache entry
# (<entry>.partial) and exit 130; the same command then continues from it and caches a settled bed
# whose particles are bit-identical to a straight settle's (the first VTK snapshot of the coupled
# run is the settled bed); the partial file is then gone.
set(dir ${CMAKE_CURRENT_BINARY_DIR}/cli_prepare_resume)
file(REMOVE_RECURSE ${dir})
set(common run geldart-b-bubble --preset smoke --set prepare.max_time=0.15 --set prepare.min_time=0.15
           --set prepare.checkpoint_interval=0.02 --set output.vtk_interval=0.029 --set run.end_time=0.0001)
set(ENV{FLUIDBED_CACHE} ${dir}/cache-a)
execute_process(COMMAND timeout --preserve-status -s INT 2 ${FB} ${common} --out ${dir}/cut
                RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_QUIET)
if(NOT rc EQUAL 130 OR NOT log MATCHES "interrupted while settling the bed")
  message(FATAL_ERROR "expected the settling to be interrupted (exit 130), got ${rc}:\n${log}")
endif()
file(GLOB partial ${dir}/cache-a/*.partial)
if(NOT partial)
  message(FATAL_ERROR "no <entry>.partial after Ctrl-C in the settling:\n${log}")
endif()
execute_process(COMMAND ${FB} ${common} --out ${dir}/resumed RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_QUIET)
if(NOT rc EQUAL 0 OR NOT log MATCHES "continuing the settling of 1100 particles from t = 0\\.[0-9]"
   OR NOT log MATCHES "settled bed cached as")
  message(FATAL_ERROR "the second run did not continue the settling (rc ${rc}):\n${log}")
endif()
file(GLOB partial ${dir}/cache-a/*.partial ${dir}/cache-a/*.tmp)
if(partial)
  message(FATAL_ERROR "the partial settling is left behind after the bed was cached: ${partial}")
endif()
set(ENV{FLUIDBED_CACHE} ${dir}/cache-b)
execute_process(COMMAND ${FB} ${common} --out ${dir}/straight RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the straight run failed with ${rc}:\n${log}")
endif()
file(SHA256 ${dir}/resumed/vtk/particles_000000000.vtk ha)
file(SHA256 ${dir}/straight/vtk/particles_000000000.vtk hb)
if(NOT ha STREQUAL hb)
  message(FATAL_ERROR "the settled bed of the interrupted and continued prepare differs from the straight one")
endif()
