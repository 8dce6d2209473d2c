add_executable(bench_env ${CMAKE_CURRENT_SOURCE_DIR}/bench_env.cpp)
target_link_libraries(bench_env PRIVATE isc3 isc3_core isc3_nn isc3_robot isc3_envs benchmark::benchmark Threads::Threads)
