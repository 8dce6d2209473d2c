#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (g++): configures
# build-asan (ISC3_SANITIZE=ON, benchmarks and the optional libtorch/MuJoCo parts off), builds,
# runs ctest; then the C ABI's thread tests under ThreadSanitizer (build-tsan). Any sanitizer
# report fails its test. Usage: scripts/sanitize.sh [ctest args...]
# Docs: docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD_DIR=${ISC3_ASAN_BUILD_DIR:-build-asan}
JOBS=${ISC3_JOBS:-$(nproc)}
start=$(date +%s)
# -O1, as the sanitizers' own documentation advises: instrumented Eigen code at -O3 takes twice as long
# to compile (panda_drive.cpp: 90 s against 44 s here) for tests that run only a little faster.
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-g1 -DCMAKE_C_FLAGS=-g1 \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DISC3_SANITIZE=ON -DISC3_BUILD_BENCHMARKS=OFF -DISC3_WITH_TORCH=OFF -DISC3_WITH_MUJOCO=OFF >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
built=$(date +%s)

# Leak checking is on (LeakSanitizer, with tests/lsan.supp for leaks inside system libraries);
# UBSan stops at the first report (-fno-sanitize-recover).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:check_initialization_order=1:strict_init_order=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
cd "$BUILD_DIR"
# The known-optimum learning tests and the 10^5-slot random-action fault runs are statistical tests
# that repeat code the rest of the suite runs under the sanitizers (230 of the stage's 550 s of test
# time); they run in the plain suite of scripts/test.sh.
ctest --output-on-failure -j "$JOBS" -E '^capi\.(python|node|install_consumer)|^Sweep\.Mpi|^KnownOptimum\.|^PandaFaults\.' "$@"
# The MPI sweep runs `isc3 sweep` under mpirun: Open MPI leaks in MPI_Init, mostly from plugins it
# dlopens and closes again, so the stacks cannot be attributed (or suppressed) by library. There
# ASan and UBSan stay on and only leak checking is off.
ASAN_OPTIONS=${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0} ctest --output-on-failure -R '^Sweep\.Mpi' "$@"
# The tests capi.python*, capi.node* and capi.install_consumer load the instrumented libisc3.so into
# uninstrumented programs: the Python and Node.js bindings and packages (into the interpreters) and the installed-package consumers (built with plain flags by CMake
# and pkg-config). The ASan runtime must then be preloaded; leak checking is off there because it would
# report CPython's, Node's, CMake's and the compilers' never-freed state. libstdc++ is preloaded too, or
# ASan's exception interceptor finds no __cxa_throw in Python (which does not link libstdc++).
# capi.node_package is left out: koffi calls into the library on a stack of its own, which ASan cannot
# follow when the library throws (and catches) an exception inside a call, so its error-path tests report
# false stack overflows ("ASan is ignoring requested __asan_handle_no_return"); capi.node runs the same
# library through koffi without exceptions, and the error paths run under ASan in capi.c_client and
# capi.python*.
env LD_PRELOAD="$(g++ -print-file-name=libasan.so) $(g++ -print-file-name=libstdc++.so)" ASAN_OPTIONS=detect_leaks=0 \
  ctest --output-on-failure -R '^capi\.(python|node|install_consumer)' -E '^capi\.node_package$' "$@"
asan_done=$(date +%s)
cd "$ROOT"

# ThreadSanitizer (a separate build: TSan and ASan do not mix) for the C ABI's thread tests only:
# libisc3 and the C clients, the rest of the suite is single-threaded per object and covered above.
TSAN_DIR=${ISC3_TSAN_BUILD_DIR:-build-tsan}
cmake -S . -B "$TSAN_DIR" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS="-g1 -fsanitize=thread" \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DCMAKE_C_FLAGS="-g1 -fsanitize=thread" -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread \
  -DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=thread -DISC3_BUILD_BENCHMARKS=OFF -DISC3_WITH_TORCH=OFF \
  -DISC3_WITH_MUJOCO=OFF -DISC3_WITH_MPI=OFF >/dev/null
cmake --build "$TSAN_DIR" -j "$JOBS" --target capi_c_threads capi_c_client
tsan_built=$(date +%s)
# LP_NUM_THREADS=0: OSMesa's llvmpipe rasterises on the calling thread; its own (uninstrumented)
# worker threads otherwise show up as races inside libOSMesa.
(cd "$TSAN_DIR" && LP_NUM_THREADS=0 TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1} \
  ctest --output-on-failure -R '^capi\.(c_threads|c_client)$' "$@")
echo "sanitize: passed (ASan build $(( built - start )) s, tests $(( asan_done - built )) s;" \
  "TSan build $(( tsan_built - asan_done )) s, tests $(( $(date +%s) - tsan_built )) s)"
