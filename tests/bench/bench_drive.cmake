# bench_drive: slots per second of the drive system G against the bare ODE steps of the same model,
# MuJoCo 2.2.2 stepping the same URDF (optional: -DISC3_WITH_MUJOCO=ON, needs libmujoco-dev and
# libqhull-dev), and the Reach task's steps per second against panda-gym's.
add_executable(bench_drive ${CMAKE_CURRENT_SOURCE_DIR}/bench_drive.cpp)
target_link_libraries(bench_drive PRIVATE isc3_envs benchmark::benchmark Threads::Threads)
target_compile_definitions(bench_drive PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(ISC3_WITH_MUJOCO)
  find_package(mujoco REQUIRED)
  target_link_libraries(bench_drive PRIVATE mujoco::mujoco)
  target_compile_definitions(bench_drive PRIVATE ISC3_WITH_MUJOCO=1)
endif()
