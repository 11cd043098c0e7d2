# module phantom: the deterministic demo micro-CT series (boodle phantom).
add_library(boodle_phantom STATIC shape.cpp phantom.cpp manifest.cpp write.cpp)
add_library(boodle::phantom ALIAS boodle_phantom)
target_link_libraries(boodle_phantom PUBLIC boodle::core boodle::volume)
boodle_target_defaults(boodle_phantom)
