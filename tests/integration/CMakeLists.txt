# End-to-end tests: they run the real `boodle` CLI.
boodle_add_test(test_cli CLI SOURCES cli_test.cpp
  LIBS boodle::store boodle::io boodle::phantom nlohmann_json::nlohmann_json)
boodle_add_test(test_landmarks_cli CLI SOURCES landmarks_cli_test.cpp
  LIBS boodle::store boodle::phantom boodle::demo boodle::scans nlohmann_json::nlohmann_json)
boodle_add_test(test_optimise_cli CLI SOURCES optimise_cli_test.cpp LIBS boodle::core boodle::volume nlohmann_json::nlohmann_json)
boodle_add_test(test_report_cli CLI SOURCES report_cli_test.cpp
  LIBS boodle::volume nlohmann_json::nlohmann_json)
# 1 thread = 2 threads = mpirun -np 3 (the MPI cases skip without mpirun or MPI).
boodle_add_test(test_optimise_mpi CLI SOURCES optimise_mpi_test.cpp
  LIBS boodle::optimize nlohmann_json::nlohmann_json)
# `boodle serve` as a process: the URL line, the token, Origin, SIGINT, two servers at once.
boodle_add_test(test_serve_cli CLI SOURCES serve_cli_test.cpp LIBS boodle_server_client boodle::volume)
# `boodle graph check | dot` (behaviour graphs, docs/graphs.md).
boodle_add_test(test_graph_cli CLI SOURCES graph_cli_test.cpp LIBS boodle::volume nlohmann_json::nlohmann_json)

# The web UI: its unit tests (vitest) and the end-to-end walk through the workflow in headless
# Chromium against the real `boodle serve` (ui/e2e/run.mjs). Both skip (exit 77) when Node, the
# UI's packages, its build or Chromium are missing, so a C++-only machine still passes.
set(boodle_ui_dir ${PROJECT_SOURCE_DIR}/ui)
find_program(BOODLE_NODE node)
find_program(BOODLE_NPM npm)
if(BOODLE_NODE)
  add_test(NAME ui_e2e COMMAND ${BOODLE_NODE} ${boodle_ui_dir}/e2e/run.mjs
    --boodle $<TARGET_FILE:boodle> --out ${CMAKE_CURRENT_BINARY_DIR}/e2e-shots)
  set_tests_properties(ui_e2e PROPERTIES LABELS CLI TIMEOUT 1800 SKIP_RETURN_CODE 77
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} RESOURCE_LOCK boodle_ui)
endif()
if(BOODLE_NPM)
  add_test(NAME ui_vitest COMMAND sh -c
    "if [ ! -d node_modules ]; then echo 'ui_vitest skipped: no ui/node_modules (npm ci)'; exit 77; fi; exec '${BOODLE_NPM}' test"
    WORKING_DIRECTORY ${boodle_ui_dir})
  set_tests_properties(ui_vitest PROPERTIES LABELS CLI TIMEOUT 300 SKIP_RETURN_CODE 77 RESOURCE_LOCK boodle_ui)
endif()
