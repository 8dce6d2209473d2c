# Benchmark programs (Google Benchmark): build/bin/bench_<name>. They print figures and ratios
# against reference runs; they are not tests. A bench with special needs has bench_<name>.cmake.
find_package(benchmark REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${name}.cmake)
  else()
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE isc3_core isc3_nn isc3_robot isc3_envs isc3_agents isc3_render benchmark::benchmark Threads::Threads)
  endif()
endforeach()
