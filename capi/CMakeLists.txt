# capi: the only public ABI (libisc3.so + capi/include/isc3/isc3.h), the CLI (build/bin/isc3) and
# the Python binding (capi/python). Depends on everything below it.
include(GNUInstallDirs)
find_package(CLI11 REQUIRED)

file(GLOB ISC3_CAPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(isc3 SHARED ${ISC3_CAPI_SOURCES})
target_include_directories(isc3 PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(isc3 PRIVATE isc3_core isc3_nn isc3_robot isc3_envs isc3_agents isc3_render Threads::Threads)
target_compile_definitions(isc3 PRIVATE ISC3_BUILDING_LIBRARY)
set_target_properties(isc3 PROPERTIES
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

# The CLI. CLI11 is slow to compile: only main.cpp includes it.
file(GLOB ISC3_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(isc3_cli ${ISC3_CLI_SOURCES})
set_target_properties(isc3_cli PROPERTIES OUTPUT_NAME isc3)
target_link_libraries(isc3_cli PRIVATE isc3_core isc3_nn isc3_robot isc3_envs isc3_agents isc3_render CLI11::CLI11
  tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads)
if(ISC3_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_link_libraries(isc3_cli PRIVATE MPI::MPI_CXX)
    target_compile_definitions(isc3_cli PRIVATE ISC3_HAVE_MPI=1)
  endif()
endif()

# Install: library, header, CLI, assets, CMake package and pkg-config file.
include(CMakePackageConfigHelpers)
install(TARGETS isc3 EXPORT isc3Targets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS isc3_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/isc3 DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/isc3/assets)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/isc3/scripts USE_SOURCE_PERMISSIONS)
install(EXPORT isc3Targets NAMESPACE isc3:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/isc3)
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/isc3Config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/isc3Config.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/isc3)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/isc3ConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/isc3Config.cmake ${CMAKE_CURRENT_BINARY_DIR}/isc3ConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/isc3)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/isc3.pc.in ${CMAKE_CURRENT_BINARY_DIR}/isc3.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/isc3.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
