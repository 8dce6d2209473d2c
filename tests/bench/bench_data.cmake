# bench_data needs only the core library (operator data): no envs, agents or render.
add_executable(bench_data ${CMAKE_CURRENT_SOURCE_DIR}/bench_data.cpp)
target_link_libraries(bench_data PRIVATE isc3_core benchmark::benchmark Threads::Threads)
