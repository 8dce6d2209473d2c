# core: configuration, random streams, the signal chain, operator data, progress, nn.
# Sources are globbed so that subsystems (core/*.cpp, core/nn/*.cpp) can grow independently.
file(GLOB ISC3_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/nn/*.cpp)
add_library(isc3_core STATIC ${ISC3_CORE_SOURCES})
target_include_directories(isc3_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
target_link_libraries(isc3_core PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/paths.hpp.in ${PROJECT_BINARY_DIR}/generated/isc3_paths.hpp @ONLY)
