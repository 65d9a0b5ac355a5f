# libFuzzer targets (issue 7): one per loader. Configured only with -DRADRAY_FUZZ=ON and
# clang; scripts/fuzz.sh builds them in build-fuzz/ (every library with
# -fsanitize=fuzzer-no-link,address,undefined) and runs each on fuzz/corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RADRAY_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

foreach(_t fuzz_json_scene fuzz_mitsuba_scene fuzz_pbrt_scene fuzz_obj_mesh fuzz_solution fuzz_gltf_scene)
  add_executable(${_t} ${_t}.cpp)
  target_link_libraries(${_t} PRIVATE radray_integrate)
  target_compile_options(${_t} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${_t} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_compile_definitions(${_t} PRIVATE RADRAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${_t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
