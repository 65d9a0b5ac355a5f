find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per module: tests/<module>/*.cpp.
function(radray_tests module lib)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(test_${module} ${_src})
  target_link_libraries(test_${module} PRIVATE ${lib} GTest::gtest_main GTest::gmock)
  target_compile_definitions(test_${module} PRIVATE
    RADRAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RADRAY_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Test suites whose name ends in "Slow" (e.g. TEST(HardMaterialsSlow, ...)) carry the
  # label "slow" as well: scripts/test.sh leaves them out, `ctest -L slow` runs them.
  gtest_discover_tests(test_${module} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       TEST_FILTER "-*Slow.*"
                       PROPERTIES LABELS ${module} DISCOVERY_TIMEOUT 60)
  gtest_discover_tests(test_${module} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       TEST_FILTER "*Slow.*"
                       PROPERTIES LABELS "${module};slow" DISCOVERY_TIMEOUT 60 TIMEOUT 1800)
endfunction()

radray_tests(core radray_core)
radray_tests(raytrace radray_raytrace)
radray_tests(radiosity radray_radiosity)
radray_tests(integrate radray_integrate)
radray_tests(apps radray_integrate)
if(TARGET test_apps)
  add_dependencies(test_apps radray_cli)
  target_compile_definitions(test_apps PRIVATE RADRAY_CLI="$<TARGET_FILE:radray_cli>")
  # The runs under mpirun (tests/apps/test_mpi_cli.cpp) when the binary is built with MPI.
  if(RADRAY_WITH_MPI)
    target_compile_definitions(test_apps PRIVATE RADRAY_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
endif()

# Every public header compiles on its own, with only the include/ directory and the
# C++ standard library (no third-party type appears in a public header).
file(GLOB _public_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/radray/*.h)
set(_header_tus "")
foreach(_h ${_public_headers})
  get_filename_component(_n ${_h} NAME_WE)
  set(_tu ${CMAKE_CURRENT_BINARY_DIR}/header_alone/${_n}.cpp)
  file(WRITE ${_tu}.in "#include <radray/${_n}.h>\n#include <radray/${_n}.h>  // and twice\n")
  configure_file(${_tu}.in ${_tu} COPYONLY)
  list(APPEND _header_tus ${_tu})
endforeach()
add_library(test_headers_alone OBJECT ${_header_tus})
target_include_directories(test_headers_alone PRIVATE ${PROJECT_SOURCE_DIR}/include)

# The layering (DESIGN.md section 4): Embree, CGAL and OpenImageIO headers appear only in
# their home files (scripts/check_includes.sh).
add_test(NAME Layering.ThirdPartyHeadersOnlyInTheirHomeFiles
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_includes.sh ${PROJECT_SOURCE_DIR})

# The hard cases (issue 7): scenes known to break renderers, each with a property test.
radray_tests(hard radray_integrate)
if(TARGET test_hard)
  add_dependencies(test_hard radray_cli)  # its end-to-end cases run the program
  target_compile_definitions(test_hard PRIVATE RADRAY_CLI="$<TARGET_FILE:radray_cli>")
endif()

# The installed package (cmake/RadrayInstall.cmake): an outside project finds it with
# find_package(radray), builds against it and renders the furnace through it.
# The consumer is built with this build's compiler and flags: static libraries built
# with sanitizers (scripts/sanitize.sh) need them at the consumer's link too.
add_test(NAME Install.ConsumerProjectBuildsAndRenders
         COMMAND ${CMAKE_COMMAND} -DBIN=${PROJECT_BINARY_DIR} -DSRC=${PROJECT_SOURCE_DIR}
                 -DCXX=${CMAKE_CXX_COMPILER} "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
                 "-DLINK_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
                 "-DPYTHON=$<$<TARGET_EXISTS:radray_python>:${Python_EXECUTABLE}>"
                 "-DPYDIR=$<$<TARGET_EXISTS:radray_python>:${RADRAY_PYTHON_INSTALL_DIR}>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run.cmake)
set_tests_properties(Install.ConsumerProjectBuildsAndRenders PROPERTIES LABELS install TIMEOUT 300)
