# Soak: many slots through the C ABI with resets and re-creations, resident memory sampled along the
# way (docs/reliability.md). Run by scripts/soak.sh (natively and under valgrind), not by ctest.
add_executable(soak_capi soak_capi.c)
set_target_properties(soak_capi PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(soak_capi PRIVATE -Wall -Wextra -pedantic)
target_link_libraries(soak_capi PRIVATE isc3 m)
