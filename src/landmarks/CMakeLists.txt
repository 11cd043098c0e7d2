add_library(boodle_landmarks STATIC
  landmark.cpp edit.cpp
  io.cpp io_slicer_json.cpp io_fcsv.cpp io_pts.cpp io_tag.cpp io_tps.cpp io_morphologika.cpp io_utf8.cpp
  voxel_index.cpp selection.cpp selection_spec.cpp)
add_library(boodle::landmarks ALIAS boodle_landmarks)
target_include_directories(boodle_landmarks PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(boodle_landmarks PUBLIC boodle::core PRIVATE nanoflann::nanoflann)
boodle_target_defaults(boodle_landmarks)
