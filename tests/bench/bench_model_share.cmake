# bench_model_share: making 64 learned envs with isc3_env_create one by one against 64 from one isc3 model
# (isc3_model_create, isc3_env_create_from_model): time and peak RSS, each way in a fresh process. The C ABI
# only (libisc3.so); the learned modules come from assets/models.
add_executable(bench_model_share ${CMAKE_CURRENT_SOURCE_DIR}/bench_model_share.cpp)
target_link_libraries(bench_model_share PRIVATE isc3)
target_compile_definitions(bench_model_share PRIVATE ISC3_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(bench_model_share PRIVATE ${PROJECT_SOURCE_DIR})
