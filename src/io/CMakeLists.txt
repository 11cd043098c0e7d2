add_library(boodle_io STATIC mesh_io.cpp ply_header.cpp)
add_library(boodle::io ALIAS boodle_io)
target_link_libraries(boodle_io PUBLIC boodle::core boodle::preprocess
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOPLY VTK::IOXML)
boodle_target_defaults(boodle_io)
