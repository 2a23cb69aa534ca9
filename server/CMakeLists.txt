# demlabd: the HTTP job daemon, over the modules of src/ (spec, job, run, store, reproduce).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(_openapi_cpp ${CMAKE_CURRENT_BINARY_DIR}/openapi_json.cpp)
add_custom_command(
  OUTPUT ${_openapi_cpp}
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/embed_openapi.py
          ${DEMLAB_SOURCE_DIR}/proto/openapi.yaml ${_openapi_cpp}
  DEPENDS ${DEMLAB_SOURCE_DIR}/proto/openapi.yaml ${CMAKE_CURRENT_SOURCE_DIR}/tools/embed_openapi.py
          ${DEMLAB_SOURCE_DIR}/proto/schemas/experiment.schema.json
          ${DEMLAB_SOURCE_DIR}/proto/schemas/campaign.schema.json
  COMMENT "Embedding proto/openapi.yaml")

# The web dashboard (client/web): esbuild bundles src/ (ECharts and the experiment schema
# included) into the build tree, then every file is embedded into demlabd as bytes. node and the
# npm packages of client/web (scripts/setup: npm ci) are build requirements.
set(_web ${DEMLAB_SOURCE_DIR}/client/web)
find_program(DEMLAB_NODE node REQUIRED)
if(NOT EXISTS ${_web}/node_modules/esbuild/package.json OR NOT EXISTS ${_web}/node_modules/echarts)
  message(FATAL_ERROR "client/web/node_modules is missing: run scripts/setup (npm ci in client/web)")
endif()
file(GLOB _web_src CONFIGURE_DEPENDS ${_web}/src/*.js)
set(_web_dist ${CMAKE_CURRENT_BINARY_DIR}/web)
add_custom_command(
  OUTPUT ${_web_dist}/app.js
  COMMAND ${DEMLAB_NODE} ${_web}/build.mjs ${_web_dist}/app.js
  WORKING_DIRECTORY ${_web}
  DEPENDS ${_web_src} ${_web}/build.mjs ${_web}/package-lock.json
          ${DEMLAB_SOURCE_DIR}/proto/schemas/experiment.schema.json
  COMMENT "Bundling the dashboard (esbuild)")
set(_dashboard_cpp ${CMAKE_CURRENT_BINARY_DIR}/dashboard_assets.cpp)
add_custom_command(
  OUTPUT ${_dashboard_cpp}
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/embed_assets.py ${_dashboard_cpp}
          /index.html=${_web}/index.html /assets/app.js=${_web_dist}/app.js
          /assets/style.css=${_web}/style.css
  DEPENDS ${_web_dist}/app.js ${_web}/index.html ${_web}/style.css
          ${CMAKE_CURRENT_SOURCE_DIR}/tools/embed_assets.py
  COMMENT "Embedding the dashboard")
# The bundle is one string literal of ~650 kB: longer than the 64 kB that -Wpedantic asks
# compilers to support, which GCC and Clang handle without trouble.
set_source_files_properties(${_dashboard_cpp} PROPERTIES COMPILE_OPTIONS -Wno-overlength-strings)

# Everything but Beast: catalog, queue, workers, router and endpoints (unit-testable).
add_library(demlab_server_core STATIC
  common/hmac.cpp common/util.cpp common/log.cpp
  ops/backup.cpp ops/retention.cpp
  catalog/db.cpp catalog/migrations.cpp catalog/writer.cpp catalog/catalog_file.cpp
  catalog/catalog_rows.cpp catalog/catalog.cpp catalog/attempts.cpp catalog/results.cpp
  catalog/users.cpp catalog/retention.cpp
  jobs/index_fields.cpp jobs/job_runner.cpp jobs/worker_pool.cpp jobs/crash_record.cpp
  jobs/cache_hygiene.cpp
  jobs/slurm_cli.cpp jobs/slurm_job_files.cpp jobs/slurm_executor.cpp
  metrics/metrics.cpp
  api/http_types.cpp api/problem.cpp api/cursor.cpp api/sse.cpp api/router.cpp
  api/job_json.cpp api/jobs_api.cpp api/submit_api.cpp api/query_params.cpp api/results_api.cpp api/misc_api.cpp api/tokens_api.cpp api/payload_access.cpp api/payload_cache.cpp
  api/dashboard_api.cpp api/analysis_api.cpp ${_openapi_cpp} ${_dashboard_cpp})
target_include_directories(demlab_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${DEMLAB_SOURCE_DIR}/src)
target_link_libraries(demlab_server_core PUBLIC nlohmann_json::nlohmann_json SQLite::SQLite3
                      Threads::Threads demlab_spec demlab_job demlab_run demlab_store
                      demlab_reproduce PRIVATE OpenSSL::Crypto demlab_warnings)

# The Beast translation units of the daemon (HTTP, and HTTPS over OpenSSL).
add_library(demlab_server_http STATIC http/server.cpp http/session.cpp)
target_link_libraries(demlab_server_http PUBLIC demlab_server_core Boost::headers PRIVATE
                      OpenSSL::SSL OpenSSL::Crypto demlab_warnings)

add_executable(demlabd main.cpp daemon.cpp daemon_options.cpp)
target_link_libraries(demlabd PRIVATE demlab_server_http demlab_version CLI11::CLI11 demlab_warnings)

# `cmake --install build --prefix /usr/local` puts demlabd in bin/ (docs/operations.md).
install(TARGETS demlabd RUNTIME DESTINATION bin)
