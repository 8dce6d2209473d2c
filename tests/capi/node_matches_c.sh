#!/usr/bin/env bash
# The Node.js example (capi/node/episode.js, through koffi) against the C reference: the first 60
# update and gain observations bit for bit, then one whole episode. koffi is installed with npm into
# <build>/node (not the source tree) when missing. Usage: node_matches_c.sh <build dir> <source dir> <lib> <c_first_obs>
set -euo pipefail
build=$1 src=$2 lib=$3 ref=$4
mkdir -p "$build/node"
if [ ! -d "$build/node/node_modules/koffi" ]; then
  (cd "$build/node" && npm install --no-save --no-audit --no-fund koffi@2 >/dev/null)
fi
export NODE_PATH="$build/node/node_modules"
"$ref" 60 > "$build/node/c_obs.txt"
node "$src/capi/node/episode.js" --obs 60 "$lib" > "$build/node/node_obs.txt"
diff "$build/node/c_obs.txt" "$build/node/node_obs.txt"
test "$(wc -l < "$build/node/node_obs.txt")" -eq 120
node "$src/capi/node/episode.js" "$lib"
echo "node_matches_c: 120 observation rows equal bit for bit"
