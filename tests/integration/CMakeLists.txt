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
