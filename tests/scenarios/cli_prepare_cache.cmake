# The prepare stage's cache (prepare.cache): the first smoke run of geldart-b-bubble settles the
# bed and writes the settled and the fluidized (t0) checkpoints; a second run loads the fluidized
# bed and must end bit-identical to the first (the final VTK snapshots of cells and particles);
# a third case with another injection velocity must reuse the same fluidized bed; a restart may
# change the injection only from before t0 (below). Then a run with
# prepare.cache=none must neither read nor write the cache. A settling that ends at prepare.max_time
# short of rest says so (the smoke bed is still falling at 0.03 s); one that reaches rest does not.
set(dir ${CMAKE_CURRENT_BINARY_DIR}/cli_prepare_cache)
file(REMOVE_RECURSE ${dir})
set(ENV{FLUIDBED_CACHE} ${dir}/cache)
set(common run geldart-b-bubble --preset smoke --set output.vtk_interval=0.029)
function(fb_run out expect)
  execute_process(COMMAND ${FB} ${common} ${ARGN} --out ${dir}/${out}
                  RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_VARIABLE log_out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fluidbed ${common} ${ARGN} failed with ${rc}:\n${log}")
  endif()
  if(NOT log MATCHES "${expect}")
    message(FATAL_ERROR "run '${out}': expected '${expect}' in the log:\n${log}")
  endif()
endfunction()
fb_run(first "fluidized bed cached as")
fb_run(second "fluidized bed loaded from")
fb_run(third "fluidized bed loaded from" --set inject.velocity=2)
# The cell and particle snapshots at 29 ms of runs a and b must be bit-identical.
function(fb_same_snapshots a b what)
  foreach(f cells_000002900.vtk particles_000002900.vtk)
    file(SHA256 ${dir}/${a}/vtk/${f} ha)
    file(SHA256 ${dir}/${b}/vtk/${f} hb)
    if(NOT ha STREQUAL hb)
      message(FATAL_ERROR "${f}: ${what}")
    endif()
  endforeach()
endfunction()
fb_same_snapshots(first second "the run from the cached fluidized bed differs from the straight run")
file(SHA256 ${dir}/first/vtk/cells_000002900.vtk ha)
file(SHA256 ${dir}/third/vtk/cells_000002900.vtk hc)
if(ha STREQUAL hc)
  message(FATAL_ERROR "inject.velocity=2 gave the same gas field as 3 m/s: the cached nozzle schedule leaked")
endif()
# A restart's --set inject.velocity: from a checkpoint before t0 the new schedule replaces the
# checkpoint's, and the run ends bit-identical to the case run with that velocity from the start
# (third); from a checkpoint past t0 it is refused with the parameter's name.
execute_process(COMMAND ${FB} ${common} --set prepare.cache=none --set run.end_time=0.008
                        --out ${dir}/early RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the run to 0.008 s failed with ${rc}:\n${log}")
endif()
execute_process(COMMAND ${FB} run geldart-b-bubble --restart ${dir}/early/checkpoints/latest.ckpt
                        --set inject.velocity=2 --set run.end_time=0 --out ${dir}/early
                RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_QUIET)
if(NOT rc EQUAL 0 OR NOT log MATCHES "replaces the checkpoint's")
  message(FATAL_ERROR "restart before t0 with inject.velocity=2 (rc ${rc}):\n${log}")
endif()
fb_same_snapshots(early third "restarted before t0 with inject.velocity=2, the run differs from the 2 m/s case")
execute_process(COMMAND ${FB} run geldart-b-bubble --restart ${dir}/third/checkpoints/latest.ckpt
                        --set inject.velocity=3 --out ${dir}/late
                RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_VARIABLE log_out)
if(rc EQUAL 0 OR NOT "${log}${log_out}" MATCHES "inject.velocity")
  message(FATAL_ERROR "a restart past t0 with another inject.velocity was not refused (rc ${rc}):\n${log}${log_out}")
endif()
# A later fluidize.time from a checkpoint that has already injected (t = 0.029 s, t0 was 0.01 s)
# would be "before t0" by the new value, and inject a second time: refused, with the tracer named.
execute_process(COMMAND ${FB} run geldart-b-bubble --restart ${dir}/third/checkpoints/latest.ckpt
                        --set fluidize.time=0.05 --out ${dir}/late2
                RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_VARIABLE log_out)
if(rc EQUAL 0 OR NOT "${log}${log_out}" MATCHES "fluidize.time" OR NOT "${log}${log_out}" MATCHES "already injected")
  message(FATAL_ERROR "a restart with a later fluidize.time from a checkpoint that had injected was not refused (rc ${rc}):\n${log}${log_out}")
endif()
file(GLOB before ${dir}/cache/*)
file(REMOVE_RECURSE ${dir}/cache)
execute_process(COMMAND ${FB} ${common} --set prepare.cache=none --set run.end_time=0.002
                        --out ${dir}/none RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0 OR log MATCHES "cached as|loaded from" OR EXISTS ${dir}/cache)
  message(FATAL_ERROR "prepare.cache=none touched the cache (rc ${rc}):\n${log}")
endif()
if(NOT log MATCHES "not at rest at prepare.max_time")
  message(FATAL_ERROR "the smoke bed, still falling at prepare.max_time, was not reported as such:\n${log}")
endif()
execute_process(COMMAND ${FB} ${common} --set prepare.cache=none --set run.end_time=0.002
                        --set prepare.ke_ratio=1 --set prepare.min_time=0.001
                        --out ${dir}/rest RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0 OR log MATCHES "not at rest" OR NOT log MATCHES "at rest at t =")
  message(FATAL_ERROR "a settling stopped at rest (prepare.ke_ratio=1) was reported wrongly (rc ${rc}):\n${log}")
endif()
