# The prepare stage's cache (prepare.cache): the first smoke run of geldart-b-bubble settles the
# bed and writes the settled and the fluidized (t0) checkpoints; a second run loads the fluidized
# bed and must end bit-identical to the first (the final VTK snapshots of cells and particles);
# a third case with another injection velocity must reuse the same fluidized bed; a restart may
# change the injection only from before t0 (below). Then a run with
# prepare.cache=none must neither read nor write the cache. A settling that ends at prepare.max_time
# short of rest says so (the smoke bed is still falling at 0.03 s); one that reaches rest does not.
# The stage log at t0 gives the steadiness criterion's verdict: not steady, not measured (a restart
# inside the last window), steady (the A smoke bed with wide bounds).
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
# The stage log at t0 judges the bed by the steadiness criterion (fluidize.steady_*): the smoke
# bed after 10 ms is still settling into its fluidized state (height -13 % over the last 5 ms).
fb_run(first "NOT steady by the criterion.*fluidized bed cached as")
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
# That restart (at 8 ms) came after the last window's start (t0 - check = 5 ms): not measured.
if(NOT log MATCHES "steadiness criterion [(][^\n]*[)]: not measured by this run")
  message(FATAL_ERROR "a restart inside the last window did not say the criterion was not measured:\n${log}")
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
# The same criterion met: the A smoke bed carries its weight from the start (dp 1.15 W/A), and
# with 10 % bounds both windows of 2 ms hold (the report's table agrees: -4.6 % / +0.4 % in dp).
execute_process(COMMAND ${FB} run geldart-a-bubble --preset smoke --set prepare.cache=none
                        --set run.end_time=0.0051 --set fluidize.steady_dp=0.1
                        --set fluidize.steady_height=0.1 --out ${dir}/a_steady
                RESULT_VARIABLE rc ERROR_VARIABLE log OUTPUT_QUIET)
if(NOT rc EQUAL 0 OR NOT log MATCHES "fluidize: t = [^\n]* steady by the criterion [(]dp within 10.00 %, height within 10.00 % over 2 window")
  message(FATAL_ERROR "the A smoke bed with 10 % bounds was not steady by the criterion (rc ${rc}):\n${log}")
endif()
if(log MATCHES "NOT steady")
  message(FATAL_ERROR "the A smoke bed with 10 % bounds was called NOT steady:\n${log}")
endif()
