# libFuzzer targets (docs/reliability.md). Configured only with -DISC3_FUZZ=ON and clang, which builds
# the whole project with -fsanitize=fuzzer-no-link,address,undefined (top CMakeLists.txt); each target
# here links the libFuzzer main. Seed corpora: tests/fuzz/corpus/<target>/. Run: scripts/fuzz.sh.
find_package(urdfdom REQUIRED)

function(isc3_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_definitions(${name} PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

isc3_fuzz_target(fuzz_trajectory_csv isc3_core)
isc3_fuzz_target(fuzz_config_toml isc3_core)
isc3_fuzz_target(fuzz_model_file isc3_agents isc3_nn isc3_core)
isc3_fuzz_target(fuzz_urdf isc3_robot isc3_core ${urdfdom_LIBRARIES})
target_include_directories(fuzz_urdf PRIVATE ${urdfdom_INCLUDE_DIRS})
isc3_fuzz_target(fuzz_capi isc3)
target_include_directories(fuzz_capi PRIVATE ${PROJECT_SOURCE_DIR}/capi/include)
