# cmake -DBIN=<radray build dir> -DSRC=<radray source dir> [-DCXX=... -DCXX_FLAGS=...
#       -DLINK_FLAGS=...] -P run.cmake   (the compiler and flags radray was built with)
# Installs the build into BIN/install-test, then configures, builds and runs the
# consumer project against it (only CMAKE_PREFIX_PATH points at radray).
set(prefix ${BIN}/install-test)
set(compiler "")
if(CXX)
  set(compiler "-DCMAKE_CXX_COMPILER=${CXX};-DCMAKE_CXX_FLAGS=${CXX_FLAGS};-DCMAKE_EXE_LINKER_FLAGS=${LINK_FLAGS}")
endif()
file(REMOVE_RECURSE ${prefix} ${BIN}/consumer-build)
foreach(step
    "${CMAKE_COMMAND};--install;${BIN};--prefix;${prefix}"
    "${CMAKE_COMMAND};-S;${SRC}/tests/install;-B;${BIN}/consumer-build;-G;Ninja;-DCMAKE_BUILD_TYPE=Release;-DCMAKE_PREFIX_PATH=${prefix};${compiler}"
    "${CMAKE_COMMAND};--build;${BIN}/consumer-build"
    "${BIN}/consumer-build/consumer;${SRC}/scenes/hard/furnace_099.json")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${step}\n${out}\n${err}")
  endif()
endforeach()
message(STATUS "${out}")
# The Python module, when it was built: importable from the prefix with the documented
# PYTHONPATH (docs/python.md), and it renders the furnace.
if(PYTHON AND PYDIR)
  execute_process(
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYDIR} ${PYTHON} -c
            "import radray, sys; a = radray.render(sys.argv[1], width=8, height=8, elements=96); m = float(a.mean()); print('python: mean', m, radray.__file__); sys.exit(0 if abs(m - 100) <= 0.5 and a.shape == (8, 8, 3) else 1)"
            ${SRC}/scenes/hard/furnace_099.json
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "${prefix}")
    message(FATAL_ERROR "the installed Python module failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endif()
if(NOT EXISTS ${prefix}/bin/radray OR NOT EXISTS ${prefix}/include/radray/radray.h)
  message(FATAL_ERROR "install is missing bin/radray or include/radray/radray.h")
endif()
