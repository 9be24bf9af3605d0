# Run free-fall to 0.01 s, restart from its checkpoint to 0.02 s, and compare with a straight run
# to 0.02 s: the final checkpoints' particle data must be identical (the header differs only in
# the end time parameter, so compare the VTK snapshot written at the end instead).
set(dir ${CMAKE_CURRENT_BINARY_DIR}/cli_restart)
file(REMOVE_RECURSE ${dir})
# The third run restarts once more from the checkpoint at 0.01 s, into the same directory, as a
# user does after a crash past a checkpoint: the series must not hold the steps after 0.01 s
# twice, so it must equal the straight run's byte for byte.
foreach(args
    "run;free-fall;--preset;smoke;--set;run.end_time=0.01;--out;${dir}/a"
    "COPY"
    "run;free-fall;--restart;${dir}/a/checkpoints/latest.ckpt;--set;run.end_time=0.02;--out;${dir}/a"
    "run;free-fall;--restart;${dir}/mid.ckpt;--set;run.end_time=0.02;--out;${dir}/a"
    "run;free-fall;--preset;smoke;--set;run.end_time=0.02;--out;${dir}/b")
  if(args STREQUAL "COPY")
    file(COPY_FILE ${dir}/a/checkpoints/latest.ckpt ${dir}/mid.ckpt)
    continue()
  endif()
  execute_process(COMMAND ${FB} ${args} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fluidbed ${args} failed with ${rc}")
  endif()
endforeach()
file(SHA256 ${dir}/a/vtk/particles_000000200.vtk ha)
file(SHA256 ${dir}/b/vtk/particles_000000200.vtk hb)
if(NOT ha STREQUAL hb)
  message(FATAL_ERROR "restarted run differs from the straight run")
endif()
file(SHA256 ${dir}/a/series.csv sa)
file(SHA256 ${dir}/b/series.csv sb)
if(NOT sa STREQUAL sb)
  message(FATAL_ERROR "the restarted runs' series.csv differs from the straight run's "
                      "(a restart from an earlier checkpoint must replace the rows after it)")
endif()

# bench --restart times from the checkpoint: the timed steps start at its step (200) plus the
# warm-up, with its parameters.
execute_process(COMMAND ${FB} bench free-fall --restart ${dir}/b/checkpoints/latest.ckpt --steps 5
                --warmup 2 --json ${dir}/bench.json RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fluidbed bench --restart failed with ${rc}")
endif()
file(READ ${dir}/bench.json js)
string(JSON step0 GET "${js}" start_step)
if(NOT step0 EQUAL 202)
  message(FATAL_ERROR "bench --restart timed from step ${step0}, not 202")
endif()
