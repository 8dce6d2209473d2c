# render: OSMesa off-screen rendering. Only render/ includes GL.
# render: sources are globbed.
file(GLOB ISC3_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ISC3_RENDER_SOURCES)
  add_library(isc3_render STATIC ${ISC3_RENDER_SOURCES})
  target_link_libraries(isc3_render PUBLIC isc3_core isc3_robot)
else()
  add_library(isc3_render INTERFACE)
  target_link_libraries(isc3_render INTERFACE isc3_core isc3_robot)
endif()
