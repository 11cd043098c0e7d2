find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Qhull REQUIRED)
find_package(TIFF REQUIRED)
find_package(ZLIB REQUIRED)
# Boost.Beast and Asio (header-only) for the network layer of `boodle serve` and its test client.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

# Always list ITK components: without them every module's dependencies get linked.
find_package(ITK REQUIRED COMPONENTS
  ITKCommon ITKIOImageBase ITKIOGDCM ITKIONRRD ITKIONIFTI ITKIOMeta ITKIOTIFF
  ITKImageIntensity ITKImageGrid ITKSmoothing ITKCurvatureFlow ITKThresholding
  ITKConnectedComponents ITKImageStatistics ITKImageFunction ITKLabelMap)
# ITK_USE_FILE would add non-SYSTEM include paths globally; we register IO factories
# explicitly (src/volume/itk_factories.cpp) and include ITK headers as SYSTEM.
add_library(boodle_itk INTERFACE)
target_include_directories(boodle_itk SYSTEM INTERFACE ${ITK_INCLUDE_DIRS} ${ITKGDCM_INCLUDE_DIRS})
target_link_libraries(boodle_itk INTERFACE ${ITK_LIBRARIES} ${ITKGDCM_LIBRARIES})
# One Eigen per translation unit: ITK's bundled Eigen 3.3 and Debian's Eigen 3.4 share include
# guards, so make ITK use the system one that Boodle uses everywhere else.
target_compile_definitions(boodle_itk INTERFACE ITK_USE_SYSTEM_EIGEN)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # Debian's ITK 5.2 was configured with GCC, so its itk_compiler_detection.h knows only GCC
  # and stops clang (the fuzz preset) at "#error Unsupported compiler". A copy of it that gives
  # clang every C++ feature the GCC branch can report is force-included first; the copy's
  # include guard then keeps ITK's own out. Nothing changes for GCC.
  find_file(BOODLE_ITK_DETECTION itk_compiler_detection.h PATHS ${ITK_INCLUDE_DIRS}
            NO_DEFAULT_PATH REQUIRED)
  get_filename_component(itk_include_dir "${BOODLE_ITK_DETECTION}" DIRECTORY)
  file(READ "${BOODLE_ITK_DETECTION}" itk_detection)
  file(READ "${itk_include_dir}/compilers/ITK_COMPILER_INFO_GNU_CXX.h" itk_gnu_info)
  string(REGEX MATCHALL "define ITK_COMPILER_CXX_[A-Z_]+ 1" itk_features "${itk_gnu_info}")
  list(REMOVE_DUPLICATES itk_features)
  list(TRANSFORM itk_features PREPEND "#  ")
  list(JOIN itk_features "\n" itk_features)
  set(itk_gnu_branch "#  if ITK_COMPILER_IS_GNU\n\n#    include \"compilers/ITK_COMPILER_INFO_GNU_CXX.h\"\n")
  string(FIND "${itk_detection}" "${itk_gnu_branch}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "BoodleDependencies: ${BOODLE_ITK_DETECTION} is not the ITK 5.2 header "
                        "this workaround knows; clang cannot build against this ITK")
  endif()
  string(REPLACE "${itk_gnu_branch}"
         "${itk_gnu_branch}\n#  elif ITK_COMPILER_IS_Clang\n${itk_features}\n" itk_detection
         "${itk_detection}")
  set(BOODLE_ITK_CLANG_DETECTION "${CMAKE_BINARY_DIR}/itk_clang/itk_compiler_detection.h")
  file(WRITE "${BOODLE_ITK_CLANG_DETECTION}" "${itk_detection}")
  target_compile_options(boodle_itk INTERFACE -include "${BOODLE_ITK_CLANG_DETECTION}")
endif()
if(BOODLE_SANITIZE)
  # ITK 5.2's neighbourhood iterators offset null pointers in header templates that get
  # instantiated in our translation units; UBSan would abort on ITK's code, not ours.
  target_compile_options(boodle_itk INTERFACE -fno-sanitize=pointer-overflow)
endif()

find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel FiltersCore FiltersPoints FiltersGeneral
  IOXML IOPLY)

# xxHash ships no CMake config on Debian 12.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY NAMES xxhash REQUIRED)
add_library(boodle_xxhash INTERFACE)
target_include_directories(boodle_xxhash SYSTEM INTERFACE ${XXHASH_INCLUDE_DIR})
target_link_libraries(boodle_xxhash INTERFACE ${XXHASH_LIBRARY})

# Open MPI (optional): the MPI evaluator of `mpirun -np N boodle optimise` (src/optimize/mpi.cpp,
# the only file that includes mpi.h). Without it, or with -DBOODLE_WITH_MPI=OFF, every
# evaluation runs on threads and the rest of Boodle is the same.
option(BOODLE_WITH_MPI "Build the MPI evaluator (mpirun -np N boodle optimise)" ON)
set(BOODLE_HAVE_MPI OFF)
if(BOODLE_WITH_MPI)
  find_package(MPI COMPONENTS C)
  if(MPI_C_FOUND)
    set(BOODLE_HAVE_MPI ON)
  else()
    message(STATUS "BOODLE_WITH_MPI: no MPI found (Debian: libopenmpi-dev); building without it")
  endif()
endif()

# pagmo2 (optional): NSGA-II and CMA-ES for the optimiser's "nsga2" and "cmaes" algorithms
# (src/optimize/pagmo_adapter.cpp, the only file that includes pagmo). Without it, or with
# -DBOODLE_WITH_PAGMO=OFF, the binary GA is the only algorithm and the rest of Boodle is the same.
option(BOODLE_WITH_PAGMO "Build the pagmo2 algorithms (NSGA-II, CMA-ES) of boodle optimise" ON)
set(BOODLE_HAVE_PAGMO OFF)
if(BOODLE_WITH_PAGMO)
  find_package(pagmo QUIET)
  if(pagmo_FOUND)
    set(BOODLE_HAVE_PAGMO ON)
  else()
    message(STATUS "BOODLE_WITH_PAGMO: no pagmo2 found (Debian: libpagmo-dev); building without it")
  endif()
endif()
