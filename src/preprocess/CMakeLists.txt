add_library(boodle_preprocess STATIC pipeline.cpp params.cpp processed_scan.cpp kernels/median.cpp)
add_library(boodle::preprocess ALIAS boodle_preprocess)
target_link_libraries(boodle_preprocess PUBLIC boodle::core boodle::volume
  PRIVATE boodle_itk VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore VTK::FiltersPoints)
target_include_directories(boodle_preprocess PRIVATE ${PROJECT_SOURCE_DIR}/src)
boodle_target_defaults(boodle_preprocess)
