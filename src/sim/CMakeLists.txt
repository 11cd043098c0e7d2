# module sim: the cell engine (XPBD cells, biology, fields, scenes, ParaView output).
add_library(boodle_sim STATIC
  model.cpp world.cpp contacts.cpp step.cpp biology.cpp behaviour.cpp fields.cpp scene.cpp
  spec_compile.cpp spec_params.cpp state_cells.cpp vtk_writer.cpp collision_mesh.cpp order.cpp
  graph_read.cpp graph_nodes.cpp graph_compile.cpp graph_exec.cpp graph_swap.cpp
  graph_population.cpp)
add_library(boodle::sim ALIAS boodle_sim)
target_link_libraries(boodle_sim PUBLIC boodle::core)
target_include_directories(boodle_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
boodle_target_defaults(boodle_sim)
# sqrt without errno lets the lane kernels vectorise; it changes no result.
target_compile_options(boodle_sim PRIVATE -fno-math-errno)
