# envs: ODE physics, kinematics, drive system, environments. Only envs/ includes ODE.
# Sources are globbed.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)  # double precision (dDOUBLE in ode/precision.h)
file(GLOB ISC3_ENVS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(isc3_envs STATIC ${ISC3_ENVS_SOURCES})
target_link_libraries(isc3_envs PUBLIC isc3_core isc3_robot PRIVATE PkgConfig::ODE)
