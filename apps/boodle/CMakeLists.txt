file(GLOB BOODLE_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(boodle main.cpp ${BOODLE_CLI_COMMANDS})
target_link_libraries(boodle PRIVATE CLI11::CLI11 boodle::core)
foreach(module volume preprocess store phantom io scans sim optimize landmarks population demo app server server_net)
  if(TARGET boodle_${module})
    target_link_libraries(boodle PRIVATE boodle::${module})
  endif()
endforeach()
boodle_target_defaults(boodle)
# `boodle serve` serves the UI's build from here unless --ui says otherwise (ui/ builds to ui/dist).
set_source_files_properties(cmd_serve.cpp PROPERTIES
  COMPILE_DEFINITIONS "BOODLE_UI_DIST=\"${PROJECT_SOURCE_DIR}/ui/dist\"")
