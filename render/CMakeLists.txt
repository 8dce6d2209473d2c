# render: OSMesa off-screen rendering. Only render/ includes GL. Sources are globbed.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)  # llvmpipe; GL_GLEXT_PROTOTYPES needs only -lOSMesa
find_package(assimp REQUIRED)                              # assimp::assimp (STL, OBJ, COLLADA meshes)
find_package(PNG REQUIRED)                                 # PNG::PNG
file(GLOB ISC3_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(isc3_render STATIC ${ISC3_RENDER_SOURCES})
target_link_libraries(isc3_render PUBLIC isc3_core isc3_robot PRIVATE PkgConfig::OSMESA assimp::assimp PNG::PNG)
