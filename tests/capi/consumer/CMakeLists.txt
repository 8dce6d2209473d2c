# A downstream project that finds an installed isc3 with find_package (used by install_consumer.sh).
cmake_minimum_required(VERSION 3.20)
project(isc3_consumer C)
find_package(isc3 REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE isc3::isc3)
