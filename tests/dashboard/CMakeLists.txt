# End-to-end browser tests of the dashboard (ctest -L dashboard): Debian's chromium driven by
# playwright-core (client/web/node_modules, scripts/setup) against a real demlabd.
find_program(DEMLAB_NODE node REQUIRED)
add_test(NAME dashboard.e2e
         COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_test.mjs $<TARGET_FILE:demlabd>
                 ${CMAKE_CURRENT_BINARY_DIR})
# PROCESSORS 2: under `ctest -j2` (CI's two cores) it runs alone, so chromium, the ASan daemon and
# its jobs do not compete with other tests (budget: 90 s wall there).
set_tests_properties(dashboard.e2e PROPERTIES LABELS dashboard TIMEOUT 180 PROCESSORS 2)
add_test(NAME dashboard.analysis COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/analysis_test.mjs)
set_tests_properties(dashboard.analysis PROPERTIES LABELS dashboard TIMEOUT 30)
# The particle view's geometry (periodic images, contacts, non-affine displacement, void-cell
# polygons) and the campaign page's Table 2 texts ("one run", the footnote on holds); plain node.
add_test(NAME dashboard.geometry COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/geometry_test.mjs)
set_tests_properties(dashboard.geometry PROPERTIES LABELS dashboard TIMEOUT 30)
# Layout and behaviour (issue 28): results first, particle view, live runs, an outage (the daemon
# stopped and restarted on its port), the form's refusals, phones (390 px) and axe-core checks.
add_test(NAME dashboard.ux
         COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/ux_test.mjs $<TARGET_FILE:demlabd>
                 ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(dashboard.ux PROPERTIES LABELS dashboard TIMEOUT 240 PROCESSORS 2)
