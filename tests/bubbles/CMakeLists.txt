# Bubble analysis: labelling (planar, depth-averaged, 3-D), tracking, restart state, K_be,
# correlations on synthetic fields; pictures, plots and the report on a synthetic run directory.
fb_add_test(test_bubbles LABELS unit physics
  SOURCES test_labelling.cpp test_labelling_3d.cpp test_tracking.cpp test_restart.cpp
          test_mass_transfer.cpp test_correlations.cpp test_pictures.cpp test_system_report.cpp
          synthetic.cpp
          ${PROJECT_SOURCE_DIR}/scenarios/cli/report.cpp
  LIBS fb_bubbles)

# The report when gnuplot is not on the PATH: its own process, since the gnuplot probe is made
# once per process.
fb_add_test(test_bubbles_no_gnuplot LABELS unit
  SOURCES test_report_no_gnuplot.cpp synthetic.cpp ${PROJECT_SOURCE_DIR}/scenarios/cli/report.cpp
  LIBS fb_bubbles)

# geldart-b-bubble (smoke preset, shortened) run straight and with a restart half way: the same
# bubble files; and the report of that small real run (pictures, tracer budget).
fb_add_test(test_bubbles_run LABELS scenario
  SOURCES test_bubble_run.cpp ${PROJECT_SOURCE_DIR}/scenarios/cli/report.cpp
  LIBS fb_scenarios fb_bubbles)
