# tests/nn: test_nn (always; also compares with the committed libtorch reference vectors) and, with
# -DISC3_WITH_TORCH=ON, test_nn_torch, which recomputes those references with libtorch and rewrites them
# (ISC3_NN_WRITE_REFERENCE=1) into tests/data/nn/. Torch code lives in torch_reference.cpp only.
# test_nn links isc3_agents for one test: the learned modules of a slot allocate nothing (test_alloc.cpp).
file(GLOB nn_test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(test_nn ${nn_test_srcs})
target_link_libraries(test_nn PRIVATE isc3_nn isc3_agents nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main Threads::Threads)
target_compile_definitions(test_nn PRIVATE
  ISC3_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data"
  ISC3_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_nn DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${CMAKE_BINARY_DIR} PROPERTIES LABELS nn)

if(ISC3_WITH_TORCH)
  find_package(Torch REQUIRED)
  add_executable(test_nn_torch ${CMAKE_CURRENT_SOURCE_DIR}/torch_reference.cpp)
  target_link_libraries(test_nn_torch PRIVATE isc3_nn nlohmann_json::nlohmann_json ${TORCH_LIBRARIES}
                        GTest::gtest GTest::gtest_main Threads::Threads)
  target_compile_definitions(test_nn_torch PRIVATE ISC3_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")
  gtest_discover_tests(test_nn_torch DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                       PROPERTIES LABELS "nn;torch")
endif()
