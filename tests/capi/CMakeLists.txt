# The C ABI from its users' side, all against libisc3.so: a C99 client, the Python binding and package
# (capi/python, with its Gymnasium and PettingZoo environments) and the Node.js example and package (capi/node).
add_executable(capi_c_client c_client.c)
set_target_properties(capi_c_client PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_c_client PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(capi_c_client PRIVATE isc3)
# The model tests load the learned modules of assets/models.
target_compile_definitions(capi_c_client PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME capi.c_client COMMAND capi_c_client WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(capi.c_client PROPERTIES LABELS capi TIMEOUT 120)

# Threads: destroy while stepping, two threads on one env, many threads on one learned model (also
# under TSan: scripts/sanitize.sh).
add_executable(capi_c_threads c_threads.c)
set_target_properties(capi_c_threads PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_c_threads PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(capi_c_threads PRIVATE isc3 Threads::Threads)
target_compile_definitions(capi_c_threads PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME capi.c_threads COMMAND capi_c_threads WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(capi.c_threads PROPERTIES LABELS capi TIMEOUT 600)

# Node.js through koffi: the example (capi.node) equals the C client's first observations bit for bit; the
# package (capi/node: Env, VectorEnv, Isc3Error, library discovery) passes its node:test tests
# (capi.node_package). Both install koffi into <build>/node when it is missing, one at a time (RESOURCE_LOCK).
add_executable(capi_c_first_obs c_first_obs.c)
set_target_properties(capi_c_first_obs PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_c_first_obs PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(capi_c_first_obs PRIVATE isc3)

find_program(NODE_EXECUTABLE node)
find_program(NPM_EXECUTABLE npm)
if(NODE_EXECUTABLE AND NPM_EXECUTABLE)
  add_test(NAME capi.node COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node_matches_c.sh ${CMAKE_BINARY_DIR}
    ${PROJECT_SOURCE_DIR} $<TARGET_FILE:isc3> $<TARGET_FILE:capi_c_first_obs>)
  set_tests_properties(capi.node PROPERTIES LABELS capi TIMEOUT 300 RESOURCE_LOCK isc3_node_modules)
  add_test(NAME capi.node_package COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node_package.sh ${CMAKE_BINARY_DIR}
    ${PROJECT_SOURCE_DIR} $<TARGET_FILE:isc3>)
  set_tests_properties(capi.node_package PROPERTIES LABELS capi TIMEOUT 300 RESOURCE_LOCK isc3_node_modules)
else()
  # Not silently dropped: without Node the Node.js tests fail, saying why.
  add_test(NAME capi.node_missing COMMAND sh -c
    "echo 'capi.node: nodejs/npm are missing (node: ${NODE_EXECUTABLE}, npm: ${NPM_EXECUTABLE}); scripts/install-deps.sh installs them (Debian packages nodejs npm)' >&2; exit 1")
  set_tests_properties(capi.node_missing PROPERTIES LABELS capi)
endif()

# Python: the binding, the package (library discovery, pip install, action checks), isc3.Model, and the Gymnasium and
# PettingZoo environments with the real packages (those two skip when gymnasium / pettingzoo do not import;
# ISC3_PYDEPS, folders joined by ':', in ctest's environment puts them on sys.path, e.g. sources run in place).
find_program(DEBIAN_PYTHON3 /usr/bin/python3)
if(DEBIAN_PYTHON3)
  set(ISC3_PYTHON_TEST_ENV
    "ISC3_LIBRARY=$<TARGET_FILE:isc3>;PYTHONPATH=${PROJECT_SOURCE_DIR}/capi/python;PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME capi.python COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_python_binding.py
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  foreach(t package model gym pettingzoo)
    add_test(NAME capi.python_${t} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_python_${t}.py
      WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  endforeach()
  set_tests_properties(capi.python capi.python_package capi.python_model capi.python_gym capi.python_pettingzoo PROPERTIES
    LABELS capi TIMEOUT 300 ENVIRONMENT "${ISC3_PYTHON_TEST_ENV}")
endif()

# The installed package: find_package(isc3) and pkg-config consumers build and run.
add_test(NAME capi.install_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(capi.install_consumer PROPERTIES LABELS capi TIMEOUT 300)
