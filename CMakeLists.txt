cmake_minimum_required(VERSION 3.25)
project(radray VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(RADRAY_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RADRAY_BUILD_BENCH "Build the bench/ runners" ON)
# The radray binary across MPI ranks (docs/mpi.md): on when Open MPI (libopenmpi-dev) is
# found; without it, or OFF, the binary runs as one process exactly as it always did.
option(RADRAY_MPI "Build the radray binary to run under mpirun when MPI is found" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/RadrayDeps.cmake)

function(radray_module name)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_library(radray_${name} STATIC ${_src})
  target_compile_options(radray_${name} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  target_include_directories(radray_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
           $<INSTALL_INTERFACE:include>)
endfunction()

# core <- raytrace <- radiosity <- integrate <- apps
radray_module(core)
target_link_libraries(radray_core
  PUBLIC glm::glm TBB::tbb
  PRIVATE OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util nlohmann_json::nlohmann_json
          pugixml::pugixml assimp::assimp fmt::fmt ZLIB::ZLIB)

radray_module(raytrace)
target_link_libraries(radray_raytrace PUBLIC radray_core PRIVATE embree)

radray_module(radiosity)
find_package(CGAL REQUIRED)
target_link_libraries(radray_radiosity PUBLIC radray_raytrace PRIVATE CGAL::CGAL)  # only the mesher meshes

radray_module(integrate)
target_link_libraries(radray_integrate PUBLIC radray_radiosity)

add_library(radray INTERFACE)
target_link_libraries(radray INTERFACE radray_integrate)
add_library(radray::radray ALIAS radray)

file(GLOB _apps_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cpp)
add_executable(radray_cli ${_apps_src})
set_target_properties(radray_cli PROPERTIES OUTPUT_NAME radray)
target_link_libraries(radray_cli PRIVATE radray::radray CLI11::CLI11)
# MPI lives in one file, apps/mpi/mpi_cluster.cpp (the Cluster of integrate/cluster.h);
# without it apps/local_cluster.cpp's one-process Cluster stands in.
set(RADRAY_WITH_MPI OFF)
if(RADRAY_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # MPI's C API only (the C++ bindings are deprecated)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(RADRAY_WITH_MPI ON)
    target_sources(radray_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/apps/mpi/mpi_cluster.cpp)
    target_link_libraries(radray_cli PRIVATE MPI::MPI_CXX)
    target_compile_definitions(radray_cli PRIVATE RADRAY_WITH_MPI=1)
    message(STATUS "radray: MPI found (${MPI_CXX_LIBRARIES}); radray runs under ${MPIEXEC_EXECUTABLE}")
  else()
    message(STATUS "radray: MPI not found; the radray binary runs as one process (RADRAY_MPI off)")
  endif()
endif()

if(RADRAY_BUILD_TESTS)
  enable_testing()
endif()

# The Python module (python/, docs/python.md), when pybind11 is installed. Debian's
# /usr/bin/python3 is the default interpreter: it is the one that sees python3-numpy.
option(RADRAY_BUILD_PYTHON "Build the Python module when pybind11 is found" ON)
if(RADRAY_BUILD_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
  endif()
  find_package(Python 3 COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND AND Python_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "radray: pybind11 or Python not found; the Python module is not built")
  endif()
endif()

# After the Python module: the install test passes the module's install directory on.
if(RADRAY_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# examples/: programs that embed radray, built (and run by ctest) to keep them working.
option(RADRAY_BUILD_EXAMPLES "Build the examples/ programs" ON)
if(RADRAY_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(RADRAY_BUILD_BENCH)
  add_subdirectory(bench)
endif()
option(RADRAY_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
if(RADRAY_FUZZ)
  add_subdirectory(fuzz)
endif()

include(cmake/RadrayInstall.cmake)
