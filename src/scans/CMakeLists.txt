add_library(boodle_scans STATIC scans.cpp)
add_library(boodle::scans ALIAS boodle_scans)
target_link_libraries(boodle_scans PUBLIC boodle::core boodle::volume boodle::preprocess
  boodle::store boodle::io)
boodle_target_defaults(boodle_scans)
