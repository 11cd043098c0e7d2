# module server: the REST API over the workflow layer (no network code), and the network layer
# (Boost.Beast, in beast_server.cpp only) of `boodle serve`.
add_library(boodle_server STATIC http.cpp hub.cpp router.cpp jobs.cpp api.cpp routes_session.cpp
  decode.cpp routes_landmarks.cpp routes_selections.cpp routes_cells.cpp
  frame.cpp routes_simulation.cpp routes_runs.cpp
  routes_project.cpp binary.cpp)
add_library(boodle::server ALIAS boodle_server)
target_link_libraries(boodle_server PUBLIC boodle::core boodle::app nlohmann_json::nlohmann_json)
boodle_target_defaults(boodle_server)

# The network layer (Server::start, server.hpp): its own small target so that the REST API and
# its tests never wait for Beast (~17 s per translation unit that includes it). access.cpp holds
# its decisions (token, Host, Origin, target decoding, static files), free of Beast.
add_library(boodle_server_net STATIC beast_server.cpp access.cpp)
add_library(boodle::server_net ALIAS boodle_server_net)
target_link_libraries(boodle_server_net PUBLIC boodle::server PRIVATE Boost::headers Threads::Threads)
boodle_target_defaults(boodle_server_net)
# GCC's -Wtsan: Asio uses std::atomic_thread_fence, which ThreadSanitizer does not model; keep
# the tsan preset building (-Werror) and read any report inside Asio with that in mind.
if(BOODLE_TSAN)
  target_compile_options(boodle_server_net PRIVATE -Wno-tsan)
endif()
