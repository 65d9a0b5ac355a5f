# Programs that embed radray the way an application would (docs/api.md, docs/python.md).
add_executable(example_turntable turntable.cpp)
target_link_libraries(example_turntable PRIVATE radray::radray)

if(RADRAY_BUILD_TESTS)
  # Run small, so that the examples keep working; the outputs go to the build tree.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/turntable)
  add_test(NAME Examples.TurntableCpp COMMAND example_turntable ${CMAKE_CURRENT_BINARY_DIR}/turntable 48 2)
  set_tests_properties(Examples.TurntableCpp PROPERTIES LABELS examples TIMEOUT 300)
  if(TARGET radray_python)
    add_test(NAME Examples.TurntablePython
             COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/turntable.py
                     --out ${CMAKE_CURRENT_BINARY_DIR}/turntable/contact_sheet.png --size 48 --spp 2)
    set_tests_properties(Examples.TurntablePython PROPERTIES LABELS examples TIMEOUT 300
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  endif()
endif()
