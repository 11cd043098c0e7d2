# One test executable per module.
boodle_add_test(test_core SOURCES core_test.cpp LIBS boodle::core)
boodle_add_test(test_store SOURCES store_test.cpp store_state_data_test.cpp store_runs_test.cpp
  store_selection_blob_test.cpp LIBS boodle::store)
target_include_directories(test_store PRIVATE ${PROJECT_SOURCE_DIR}/src/store)
boodle_add_test(test_io SOURCES io_ply_test.cpp LIBS boodle::io)
boodle_add_test(test_volume SOURCES volume_test.cpp LIBS boodle::volume boodle_itk TIFF::TIFF)
boodle_add_test(test_volume_header SOURCES volume_header_test.cpp
  LIBS boodle::volume boodle::app boodle::phantom)
target_include_directories(test_volume_header PRIVATE ${PROJECT_SOURCE_DIR}/src/volume)
boodle_add_test(test_preprocess SOURCES preprocess_test.cpp preprocess_median_test.cpp
  LIBS boodle::preprocess boodle_itk)
target_include_directories(test_preprocess PRIVATE ${PROJECT_SOURCE_DIR}/src)
boodle_add_test(test_phantom SOURCES phantom_test.cpp LIBS boodle::phantom boodle::volume)
boodle_add_test(test_landmarks SOURCES landmarks_io_test.cpp landmarks_set_test.cpp landmarks_selection_test.cpp
  landmarks_text_test.cpp LIBS boodle::landmarks)
target_include_directories(test_landmarks PRIVATE ${PROJECT_SOURCE_DIR}/src/landmarks)
boodle_add_test(test_population SOURCES population_test.cpp LIBS boodle::population)
boodle_add_test(test_sim SOURCES sim_cell_test.cpp sim_behaviour_test.cpp sim_scene_test.cpp sim_alloc_test.cpp
  sim_registry_test.cpp sim_field_test.cpp sim_scene_limits_test.cpp sim_collider_test.cpp sim_order_test.cpp
  sim_spec_test.cpp sim_graph_test.cpp sim_population_graph_test.cpp
  LIBS boodle::sim boodle::io)
target_include_directories(test_sim PRIVATE ${PROJECT_SOURCE_DIR}/src/sim)
boodle_add_test(test_app SOURCES app_test.cpp app_optimise_test.cpp app_preview_test.cpp LIBS boodle::app)
# The pagmo2 algorithms (NSGA-II, CMA-ES): the adapter on toy problems, and runs of the mock.
boodle_add_test(test_optimize_pagmo SOURCES optimize_pagmo_test.cpp LIBS boodle::optimize)
boodle_add_test(test_app_pagmo SOURCES app_optimise_pagmo_test.cpp LIBS boodle::app)
boodle_add_test(test_app_report SOURCES app_report_test.cpp LIBS boodle::app)
boodle_add_test(test_app_live SOURCES app_live_simulation_test.cpp app_session_test.cpp LIBS boodle::app)
boodle_add_test(test_app_view SOURCES app_view_test.cpp app_scan_cache_test.cpp LIBS boodle::app)
boodle_add_test(test_optimize SOURCES optimize_genome_test.cpp optimize_ga_test.cpp optimize_fitness_test.cpp
  optimize_experiment_test.cpp
  optimize_codec_test.cpp
  LIBS boodle::optimize)
boodle_add_test(test_server SOURCES server_test.cpp server_edit_test.cpp server_decode_test.cpp
  LIBS boodle::server)
target_include_directories(test_server PRIVATE ${PROJECT_SOURCE_DIR}/src/server)
boodle_add_test(test_server_sim SOURCES server_sim_test.cpp LIBS boodle::server)
target_include_directories(test_server_sim PRIVATE ${PROJECT_SOURCE_DIR}/src/server)
boodle_add_test(test_server_project SOURCES server_project_test.cpp LIBS boodle::server)
target_include_directories(test_server_project PRIVATE ${PROJECT_SOURCE_DIR}/src/server)
# The network layer in-process: auth, Host/Origin, static files, limits, the WebSocket stream.
boodle_add_test(test_server_net SOURCES server_net_test.cpp
  LIBS boodle::server_net boodle_server_client)
target_include_directories(test_server_net PRIVATE ${PROJECT_SOURCE_DIR}/src/server)
