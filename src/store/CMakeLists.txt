add_library(boodle_store STATIC project.cpp blobs.cpp migrations.cpp catalogue_json.cpp sqlite.cpp
  state_data.cpp runs.cpp selection_blob.cpp)
add_library(boodle::store ALIAS boodle_store)
target_link_libraries(boodle_store PUBLIC boodle::core boodle::population PRIVATE SQLite::SQLite3)
boodle_target_defaults(boodle_store)
