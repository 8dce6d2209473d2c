# The C ABI from its users' side: a C99 client and the Python binding, both against libisc3.so.
add_executable(capi_c_client c_client.c)
set_target_properties(capi_c_client PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_c_client PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(capi_c_client PRIVATE isc3)
add_test(NAME capi.c_client COMMAND capi_c_client WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(capi.c_client PROPERTIES LABELS capi TIMEOUT 120)

find_program(DEBIAN_PYTHON3 /usr/bin/python3)
if(DEBIAN_PYTHON3)
  add_test(NAME capi.python COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_python_binding.py
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(capi.python PROPERTIES LABELS capi TIMEOUT 300 ENVIRONMENT
    "ISC3_LIBRARY=$<TARGET_FILE:isc3>;PYTHONPATH=${PROJECT_SOURCE_DIR}/capi/python;PYTHONDONTWRITEBYTECODE=1")
endif()

# The installed package: find_package(isc3) and pkg-config consumers build and run.
add_test(NAME capi.install_consumer
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(capi.install_consumer PROPERTIES LABELS capi TIMEOUT 300)
