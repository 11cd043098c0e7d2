# module server: the REST API over the workflow layer (no network code), and the network layer
# (Boost.Beast, in beast_server.cpp only) of `boodle serve`.
add_library(boodle_server STATIC http.cpp hub.cpp router.cpp jobs.cpp api.cpp routes_session.cpp
  decode.cpp routes_landmarks.cpp routes_selections.cpp routes_cells.cpp
  frame.cpp routes_simulation.cpp routes_runs.cpp
  routes_project.cpp binary.cpp)
add_library(boodle::server ALIAS boodle_server)
target_link_libraries(boodle_server PUBLIC boodle::core boodle::app nlohmann_json::nlohmann_json)
boodle_target_defaults(boodle_server)
