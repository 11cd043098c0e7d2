# module demo: the demo project (phantom → import → landmarks → selections → cells).
add_library(boodle_demo STATIC demo.cpp)
add_library(boodle::demo ALIAS boodle_demo)
target_link_libraries(boodle_demo PUBLIC boodle::core boodle::phantom boodle::scans boodle::store
  boodle::population)
boodle_target_defaults(boodle_demo)
