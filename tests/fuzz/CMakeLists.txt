# Fuzz targets. Each has three parts (boodle_add_fuzz_target):
# - an OBJECT library with its LLVMFuzzerTestOneInput;
# - test_NAME_fuzz_corpus, the plain corpus driver (fuzz_driver.cpp: any compiler), which ctest
#   runs as NAME_fuzz_corpus (label "fuzz") over the committed seeds in corpus/NAME and the real
#   files named by SEEDS, then over MUTATIONS fixed-seed mutations of them;
# - with -DBOODLE_FUZZ=ON (clang, the fuzz preset): the libFuzzer binary NAME_fuzz, built by the
#   `fuzzers` target, and NAME_fuzz.seeds beside it, which scripts/fuzz reads (the binary, its
#   seed folders and files, and its -max_len).
# See docs/testing.md, "Fuzzing".

add_library(boodle_fuzz_driver STATIC fuzz_driver.cpp)
target_link_libraries(boodle_fuzz_driver PUBLIC nlohmann_json::nlohmann_json)
boodle_target_defaults(boodle_fuzz_driver)

if(BOODLE_FUZZ)
  add_custom_target(fuzzers)
endif()

set(BOODLE_REAL "${BOODLE_REAL_DATA_DIR}")

# boodle_add_fuzz_target(NAME SOURCES a.cpp ... LIBS lib ... [INCLUDES dir ...]
#                        [DEFINES X=Y ...] [SEEDS file-or-folder ...] [MUTATIONS n]
#                        [MAX_LEN bytes])
# SEEDS may be missing (../shared/data/real is not everywhere); the drivers skip what is not
# there. MAX_LEN (default 65536) bounds libFuzzer's inputs; the corpus driver takes seeds up to
# 1 MB whole.
function(boodle_add_fuzz_target name)
  cmake_parse_arguments(F "" "MUTATIONS;MAX_LEN" "SOURCES;LIBS;INCLUDES;DEFINES;SEEDS" ${ARGN})
  if(NOT F_MUTATIONS)
    set(F_MUTATIONS 2000)
  endif()
  if(NOT F_MAX_LEN)
    set(F_MAX_LEN 65536)
  endif()
  set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
  set(object boodle_${name}_fuzz_target)
  add_library(${object} OBJECT ${F_SOURCES})
  target_link_libraries(${object} PRIVATE ${F_LIBS})
  target_include_directories(${object} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${F_INCLUDES})
  target_compile_definitions(${object} PRIVATE ${F_DEFINES})
  boodle_target_defaults(${object})

  add_executable(test_${name}_fuzz_corpus fuzz_corpus_main.cpp)
  target_link_libraries(test_${name}_fuzz_corpus PRIVATE ${object} boodle_fuzz_driver ${F_LIBS})
  target_compile_definitions(test_${name}_fuzz_corpus PRIVATE BOODLE_FUZZ_NAME="${name}"
                             BOODLE_FUZZ_CORPUS_DIR="${corpus}")
  boodle_target_defaults(test_${name}_fuzz_corpus)
  add_test(NAME ${name}_fuzz_corpus
           COMMAND test_${name}_fuzz_corpus --mutations ${F_MUTATIONS} ${F_SEEDS})
  set_tests_properties(${name}_fuzz_corpus PROPERTIES TIMEOUT 600 LABELS fuzz
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")

  if(BOODLE_FUZZ)
    add_executable(${name}_fuzz $<TARGET_OBJECTS:${object}>)
    target_link_libraries(${name}_fuzz PRIVATE ${F_LIBS})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzzers ${name}_fuzz)
    set(lines "binary $<TARGET_FILE:${name}_fuzz>\nmax_len ${F_MAX_LEN}\nseed ${corpus}\n")
    foreach(seed IN LISTS F_SEEDS)
      string(APPEND lines "seed ${seed}\n")
    endforeach()
    file(GENERATE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/${name}_fuzz.seeds" CONTENT "${lines}")
  endif()
endfunction()

# The scene parser, the world and two steps (scene_fuzz.cpp).
boodle_add_fuzz_target(scene SOURCES scene_fuzz.cpp LIBS boodle::sim)

# Boodle's own volume header checks, on MetaImage, NRRD and NIfTI headers.
boodle_add_fuzz_target(volume_header SOURCES volume_header_fuzz.cpp LIBS boodle::volume
  INCLUDES ${PROJECT_SOURCE_DIR}/src/volume
  SEEDS ${BOODLE_REAL}/metaimage/frogtissue.mhd ${BOODLE_REAL}/metaimage/CT_3D_lung_fixed_mask.mha
  MUTATIONS 4000)

# The volume readers on small files: NRRD/NHDR, MHA/MHD, NIfTI, TIFF, DICOM.
boodle_add_fuzz_target(volume_read SOURCES volume_read_fuzz.cpp LIBS boodle::volume
  SEEDS ${BOODLE_REAL}/metaimage/CT_3D_lung_fixed_mask.mha ${BOODLE_REAL}/tiff
  MUTATIONS 600)

# Every landmark format: Slicer JSON, fcsv, pts, tag, TPS, Morphologika.
boodle_add_fuzz_target(landmarks SOURCES landmarks_fuzz.cpp LIBS boodle::landmarks
  SEEDS ${PROJECT_SOURCE_DIR}/tests/data/landmarks ${BOODLE_REAL}/landmarks
        ${BOODLE_REAL}/mesh-landmarks/landmarks.pts
  MUTATIONS 3000)

# What the store decodes: a selection's voxel columns, stored landmark sets and selection
# specs, and its blob files (label maps, meshes).
boodle_add_fuzz_target(store SOURCES store_fuzz.cpp
  LIBS boodle::store boodle::landmarks boodle::volume boodle::io
  INCLUDES ${PROJECT_SOURCE_DIR}/src/store ${PROJECT_SOURCE_DIR}/src/io
  MUTATIONS 2000)

# The experiment file and its genotype over the mock experiment's scene.
boodle_add_fuzz_target(experiment SOURCES experiment_fuzz.cpp LIBS boodle::optimize
  DEFINES BOODLE_FUZZ_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
  SEEDS ${PROJECT_SOURCE_DIR}/scenes/mock-experiment.json
  MUTATIONS 2000)

# Behaviour graphs: the reader, the compiler (inside a small scene, beside the built-ins and
# replacing them) and a few steps of the executor.
boodle_add_fuzz_target(graph SOURCES graph_fuzz.cpp LIBS boodle::sim nlohmann_json::nlohmann_json
  SEEDS ${PROJECT_SOURCE_DIR}/scenes/graphs
  MUTATIONS 2000)
