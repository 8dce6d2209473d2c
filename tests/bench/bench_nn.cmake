# bench_nn: the nn module at the paper's sizes; with -DISC3_WITH_TORCH=ON the same cases in libtorch
# (bench_nn.torch.cpp, the only torch translation unit) run in the same program and the ratios are printed.
# Included once per globbed bench_nn.* source: the guard keeps it to one target.
if(NOT TARGET bench_nn)
  add_executable(bench_nn ${CMAKE_CURRENT_SOURCE_DIR}/bench_nn.cpp)
  target_link_libraries(bench_nn PRIVATE isc3_nn benchmark::benchmark Threads::Threads)
  if(ISC3_WITH_TORCH)
    find_package(Torch REQUIRED)
    target_sources(bench_nn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bench_nn.torch.cpp)
    target_link_libraries(bench_nn PRIVATE ${TORCH_LIBRARIES})
    target_compile_definitions(bench_nn PRIVATE ISC3_BENCH_WITH_TORCH=1)
  endif()
endif()
