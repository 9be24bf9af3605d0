# Numerical stability on hard cases (issue #8 item 5). The programmatic scenes take well under a
# second each and run in the sanitizer tier too (physics); the scenario runs use the smoke beds
# (a few seconds in Release; the settled bed comes from the test run's prepared-bed cache) and run
# with the scenario tier.
fb_add_test(stability_fields LABELS physics stability SOURCES test_fields.cpp
            LIBS fb_gas fb_coupling fb_dem fb_integration)
fb_add_test(stability_scenes LABELS scenario stability SOURCES test_scenes.cpp LIBS fb_scenarios)
