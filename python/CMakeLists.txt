include(GNUInstallDirs)
# The Python module `radray` (docs/python.md): built when pybind11 is found (Debian's
# pybind11-dev; scripts/deps.sh installs it), for Debian's python3 by default.
pybind11_add_module(radray_python MODULE radray_py.cpp)
set_target_properties(radray_python PROPERTIES OUTPUT_NAME radray
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(radray_python PRIVATE radray::radray)

# Where `cmake --install` puts it: PYTHONPATH=<prefix>/${RADRAY_PYTHON_INSTALL_DIR}.
set(RADRAY_PYTHON_INSTALL_DIR
    ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages
    CACHE STRING "Install directory of the Python module, relative to the prefix")
install(TARGETS radray_python LIBRARY DESTINATION ${RADRAY_PYTHON_INSTALL_DIR})

if(RADRAY_BUILD_TESTS)
  # pytest on python/tests, against the module just built (PYTHONPATH), with the
  # interpreter the module was built for.
  add_test(NAME Python.pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.pytest PROPERTIES LABELS python TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;RADRAY_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
