add_executable(bench_env ${CMAKE_CURRENT_SOURCE_DIR}/bench_env.cpp)
target_link_libraries(bench_env PRIVATE isc3 isc3_core isc3_nn isc3_robot isc3_envs isc3_agents benchmark::benchmark Threads::Threads)
target_compile_definitions(bench_env PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
