# Every third-party dependency is found here, once. Order matters:
#  - MPI before PCL, because VTK (pulled in by PCL) needs MPI::MPI_C;
#  - Eigen3 with NO_MODULE before PCL, or the Eigen3::Eigen target is missing.
find_package(Threads REQUIRED)
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(CGAL 5.5 REQUIRED)
find_package(embree 3.13 REQUIRED)
find_package(assimp 5.2 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Spectra REQUIRED PATHS /usr/share/spectra/cmake)
find_package(PCL 1.13 REQUIRED COMPONENTS common io search kdtree filters features surface)

# stb ships headers only, located through pkg-config.
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)
add_library(hopnav_stb INTERFACE)
target_include_directories(hopnav_stb SYSTEM INTERFACE ${STB_INCLUDE_DIR})

# PCL exports plain variables; wrap them in one target so that its headers are SYSTEM headers
# (no warnings from them) and only the files that need PCL see them.
add_library(hopnav_pcl INTERFACE)
target_include_directories(hopnav_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_link_libraries(hopnav_pcl INTERFACE ${PCL_LIBRARIES})
target_compile_definitions(hopnav_pcl INTERFACE ${PCL_DEFINITIONS})

if(HOPNAV_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(HOPNAV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# HDF5 through one target (FindHDF5 gives variables; Debian's serial build lives in a subfolder).
add_library(hopnav_hdf5 INTERFACE)
target_include_directories(hopnav_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(hopnav_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(hopnav_hdf5 INTERFACE ${HDF5_DEFINITIONS})

# The Python module (python/): pybind11 and the interpreter whose numpy it is for. Debian's
# python3 first: a pyenv or venv interpreter on PATH may lack numpy (and Debian's pybind11 builds
# for Debian's Python). Without pybind11 the module is skipped, with a message.
option(HOPNAV_PYTHON "Build the Python module hopnav (pybind11)" ON)
if(HOPNAV_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  if(Python_FOUND)
    find_package(pybind11 2.10 CONFIG)
  endif()
  if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(STATUS "no pybind11 or no Python development files: the Python module is not built")
    set(HOPNAV_PYTHON OFF)
  endif()
endif()
