# agents: SFE, SFR, D3QN, TD3, SAC, PPO, the trainers, the baselines, the env builder and the
# evaluation harness. Depends on envs and nn. Sources are globbed.
file(GLOB ISC3_AGENTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(isc3_agents STATIC ${ISC3_AGENTS_SOURCES})
target_link_libraries(isc3_agents PUBLIC isc3_envs isc3_nn PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
