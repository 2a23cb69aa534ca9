# End-to-end browser tests of the dashboard (ctest -L dashboard): Debian's chromium driven by
# playwright-core (client/web/node_modules, scripts/setup) against a real demlabd.
find_program(DEMLAB_NODE node REQUIRED)
add_test(NAME dashboard.e2e
         COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_test.mjs $<TARGET_FILE:demlabd>
                 ${CMAKE_CURRENT_BINARY_DIR})
# PROCESSORS 2: under `ctest -j2` (CI's two cores) it runs alone, so chromium, the ASan daemon and
# its jobs do not compete with other tests (budget: 90 s wall there).
set_tests_properties(dashboard.e2e PROPERTIES LABELS dashboard TIMEOUT 180 PROCESSORS 2)
# The campaign page's presentation of GET /v1/campaigns/{id}/analysis (Table 2's texts and
# footnote from the server's counts, the Series III bins' labels and map cells); plain node.
add_test(NAME dashboard.analysis COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/analysis_test.mjs)
set_tests_properties(dashboard.analysis PROPERTIES LABELS dashboard TIMEOUT 30)
# The particle view's geometry (periodic images, contacts, non-affine displacement, void-cell
# polygons and areas) and the void cells' palette (the shear ratio against its mean); plain node.
add_test(NAME dashboard.geometry COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/geometry_test.mjs)
set_tests_properties(dashboard.geometry PROPERTIES LABELS dashboard TIMEOUT 30)
# Layout and behaviour (issue 28): results first, particle view, live runs, an outage (the daemon
# stopped and restarted on its port), the form's refusals, phones (390 px) and axe-core checks.
add_test(NAME dashboard.ux
         COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/ux_test.mjs $<TARGET_FILE:demlabd>
                 ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(dashboard.ux PROPERTIES LABELS dashboard TIMEOUT 240 PROCESSORS 2)
