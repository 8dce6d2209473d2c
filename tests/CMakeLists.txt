# One Google Test binary per area (tests/<area>/*.cpp). An area with its own CMakeLists.txt builds itself.
find_package(GTest REQUIRED)
include(GoogleTest)

function(isc3_test_area area)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
    return()
  endif()
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(srcs)
    add_executable(test_${area} ${srcs})
    target_link_libraries(test_${area} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock Threads::Threads)
    target_compile_definitions(test_${area} PRIVATE
      ISC3_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      ISC3_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
      ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
      PROPERTIES LABELS ${area})
  endif()
endfunction()

isc3_test_area(core isc3_core)
isc3_test_area(nn isc3_nn)
isc3_test_area(envs isc3_envs)
isc3_test_area(teleop isc3_envs)
isc3_test_area(si isc3_agents)
isc3_test_area(rl isc3_agents)
isc3_test_area(eval isc3_agents)
isc3_test_area(render isc3_render)
isc3_test_area(capi isc3 isc3_core)
isc3_test_area(cli isc3_nn isc3_core)
isc3_test_area(reliability isc3_agents isc3_envs)
add_subdirectory(soak)

if(ISC3_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The report's Python scripts (Debian's python3 with numpy and matplotlib).
find_program(ISC3_DEBIAN_PYTHON3 /usr/bin/python3)
if(ISC3_DEBIAN_PYTHON3)
  add_test(NAME scripts.plot_frontier COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_plot_frontier.py)
  set_tests_properties(scripts.plot_frontier PROPERTIES LABELS scripts TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME scripts.frontier_table COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_frontier_table.py)
  set_tests_properties(scripts.frontier_table PROPERTIES LABELS scripts TIMEOUT 60 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME scripts.ship_select COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_ship_select.py)
  set_tests_properties(scripts.ship_select PROPERTIES LABELS scripts TIMEOUT 60 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME scripts.classic_select COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_classic_select.py)
  set_tests_properties(scripts.classic_select PROPERTIES LABELS scripts TIMEOUT 60 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
