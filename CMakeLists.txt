cmake_minimum_required(VERSION 3.20)
project(isc3 VERSION 0.1.0 LANGUAGES C CXX)

# isc3: teleoperation with semantic communication (ISC3 paper), as a library, a C ABI and a CLI.
# Layout: core (math, signals, data, nn) <- envs (ODE physics), agents (learning), render (OSMesa)
#         <- capi (the C ABI libisc3.so, the CLI, the Python binding).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ISC3_BUILD_TESTS "Build the Google Test suite" ON)
option(ISC3_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(ISC3_WITH_TORCH "Build the libtorch reference tests and benchmarks (needs libtorch-dev)" OFF)
option(ISC3_WITH_MUJOCO "Build the MuJoCo comparison benchmark (needs libmujoco-dev)" OFF)
option(ISC3_WITH_MPI "Build the MPI sweep runner (needs libopenmpi-dev)" ON)
option(ISC3_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ISC3_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; implies the sanitizers)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

if(ISC3_SANITIZE OR ISC3_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ISC3_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ISC3_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage in every library; tests/fuzz links the fuzzer main
endif()

add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra> $<$<COMPILE_LANGUAGE:CXX>:-Wpedantic>
                    $<$<COMPILE_LANGUAGE:CXX>:-Wshadow>)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Where the installed/share data (Panda model, models) lives; the build tree uses the source tree.
set(ISC3_SOURCE_ASSETS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/assets)

add_subdirectory(core)
add_subdirectory(envs)
add_subdirectory(agents)
add_subdirectory(render)
add_subdirectory(capi)

if(ISC3_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ISC3_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
