# module app: the workflow layer under every front end (the CLI, the server, the tests).
add_library(boodle_app STATIC state.cpp scans.cpp landmarks.cpp selections.cpp cells.cpp
  simulate.cpp demo_project.cpp phantom.cpp json.cpp optimise.cpp report.cpp report_html.cpp
  live_simulation.cpp session.cpp ratings.cpp json_live.cpp
  view.cpp view_pick.cpp json_view.cpp scan_cache.cpp graph.cpp)
add_library(boodle::app ALIAS boodle_app)
target_link_libraries(boodle_app PUBLIC boodle::core boodle::store boodle::scans boodle::landmarks
  boodle::population boodle::phantom boodle::demo boodle::sim boodle::io boodle::optimize)
boodle_target_defaults(boodle_app)
