#!/usr/bin/env bash
# Installs the build into a temporary prefix, then builds and runs a consumer found through
# find_package(isc3) and one found through pkg-config. Usage: install_consumer.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
export LD_LIBRARY_PATH="$tmp/prefix/lib:${LD_LIBRARY_PATH:-}"
export ISC3_ASSETS_DIR="$tmp/prefix/share/isc3/assets"
cmake -S "$src/consumer" -B "$tmp/cmake" -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/cmake" >/dev/null
"$tmp/cmake/consumer"
export PKG_CONFIG_PATH="$tmp/prefix/lib/pkgconfig"
cc -std=c99 "$src/consumer/main.c" $(pkg-config --cflags --libs isc3) -o "$tmp/pc_consumer"
"$tmp/pc_consumer"
echo "install_consumer: find_package and pkg-config consumers ran"
