# agents: SFE, SFR, D3QN, TD3, SAC, PPO, the trainer, baselines. Depends on envs and nn.
# agents: sources are globbed.
file(GLOB ISC3_AGENTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ISC3_AGENTS_SOURCES)
  add_library(isc3_agents STATIC ${ISC3_AGENTS_SOURCES})
  target_link_libraries(isc3_agents PUBLIC isc3_envs isc3_nn)
else()
  add_library(isc3_agents INTERFACE)
  target_link_libraries(isc3_agents INTERFACE isc3_envs isc3_nn)
endif()
