# bench_render: OSMesa frame rate with the project's and the official Panda meshes, encoding included.
# Links only what it uses (render -> core, robot), so it builds while other parts are being edited.
# Its own interleaved loop (no Google Benchmark): every case runs once per round.
add_executable(bench_render ${CMAKE_CURRENT_SOURCE_DIR}/bench_render.cpp)
target_link_libraries(bench_render PRIVATE isc3_render Threads::Threads)
target_compile_definitions(bench_render PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
