#!/usr/bin/env bash
# The Node.js package (capi/node: index.js, its tests in capi/node/test) against the built library:
# `npm test` (node --test) in capi/node. koffi is installed with npm into <build>/node (not the source tree)
# when missing, as node_matches_c.sh does, and found through NODE_PATH.
# Usage: node_package.sh <build dir> <source dir> <lib>
set -euo pipefail
build=$1 src=$2 lib=$3
mkdir -p "$build/node"
if [ ! -d "$build/node/node_modules/koffi" ]; then
  (cd "$build/node" && npm install --no-save --no-audit --no-fund koffi@2 >/dev/null)
fi
cd "$src/capi/node"
ISC3_LIBRARY="$lib" NODE_PATH="$build/node/node_modules${NODE_PATH:+:$NODE_PATH}" npm test --silent
