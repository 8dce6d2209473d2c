# core: configuration, random streams, the signal chain, operator data, progress (isc3_core);
# the neural-network module (core/nn -> isc3_nn); the URDF robot model (core/robot -> isc3_robot).
# Sources are globbed so that each part can grow independently.
file(GLOB ISC3_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(isc3_core STATIC ${ISC3_CORE_SOURCES})
target_include_directories(isc3_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
target_link_libraries(isc3_core PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/paths.hpp.in ${PROJECT_BINARY_DIR}/generated/isc3_paths.hpp @ONLY)

file(GLOB ISC3_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nn/*.cpp)
add_library(isc3_nn STATIC ${ISC3_NN_SOURCES})
target_link_libraries(isc3_nn PUBLIC isc3_core)

find_package(urdfdom REQUIRED)
file(GLOB ISC3_ROBOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/robot/*.cpp)
add_library(isc3_robot STATIC ${ISC3_ROBOT_SOURCES})
target_include_directories(isc3_robot PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(isc3_robot PUBLIC isc3_core PRIVATE ${urdfdom_LIBRARIES})
