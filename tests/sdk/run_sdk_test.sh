#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The plugin SDK as a vendor uses it: install PARMG into a temporary prefix, build the vendor
# project in tests/sdk/vendor_plugin out of tree against it with find_package(parmg), run the
# contract kit on the model, and map a sequence with the installed parmg through the plugin — by
# path in the config and by name on PARMG_PLUGIN_PATH — checking the map shows what the model says.
# Usage: run_sdk_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
tmp=$(mktemp -d -t parmg-sdk-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log"
cmake -S "$src/tests/sdk/vendor_plugin" -B "$tmp/vendor" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$tmp/prefix" > "$tmp/configure.log" || { cat "$tmp/configure.log"; fail "configure"; }
cmake --build "$tmp/vendor" > "$tmp/build.log" || { cat "$tmp/build.log"; fail "build"; }
lib="$tmp/vendor/plugins/libparmg_vendor_box.so"
[ -f "$lib" ] || fail "no $lib"
"$tmp/vendor/vendor_box_contract" || fail "contract kit"

parmg="$tmp/prefix/bin/parmg"
seq="$src/tests/fixtures/sequence_street"
# The installed parmg finds its own plugins and presets.
"$parmg" plugins | grep -q "radar_ism .* next to the executable  $tmp/prefix/lib/parmg/plugins" || fail "installed plugins"
PARMG_PLUGIN_PATH="$tmp/vendor/plugins" "$parmg" plugins --json > "$tmp/plugins.json"
python3 - "$tmp/plugins.json" "$lib" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
v = [p for p in j["plugins"] if p["name"] == "vendor_box"]
assert v and v[0]["origin"] == "$PARMG_PLUGIN_PATH" and v[0]["abi_version"] == 1 and v[0]["path"] == sys.argv[2], j
PY
# The installed parmg runs the contract kit on it, in a child process of its own.
PARMG_PLUGIN_PATH="$tmp/vendor/plugins" "$parmg" plugins --check --json > "$tmp/check.json" 2> "$tmp/check.log" \
  || { cat "$tmp/check.log"; fail "plugins --check"; }
python3 - "$tmp/check.json" "$lib" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
v = [p for p in j["plugins"] if p["path"] == sys.argv[2]]
assert v and v[0]["check"]["status"] == "passed" and j["check"]["failed"] == 0, j
PY

summary() { python3 -c "import json,sys; m=json.load(open(sys.argv[1]))['final_metrics']; print(m['occupied'], m['empty'])" "$1"; }
# 1. By path in the config.
cat > "$tmp/vendor.yaml" <<YAML
grid: {resolution_m: 0.25}
sensor_model:
  name: vendor_box
  plugin: $lib
  params: {p_hit: 0.9, half_size_m: 0.5}
YAML
"$parmg" map "$seq" --out "$tmp/out_path" --config "$tmp/vendor.yaml" > "$tmp/map1.log" 2>&1 || { cat "$tmp/map1.log"; fail "map by path"; }
read occ empty < <(summary "$tmp/out_path/street/summary.json")
# The model marks occupied cells and never free ones.
[ "$occ" -gt 50 ] && [ "$empty" -eq 0 ] || fail "by path: occupied $occ, empty $empty (expected > 50 and 0)"
python3 - "$tmp/out_path/street/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["config"]["sensor_model"]["name"] == "vendor_box", s["config"]["sensor_model"]
assert s["config"]["sensor_model"]["params"]["p_hit"] == 0.9
PY
# 2. By name on the search path; a larger patch marks more cells.
cat > "$tmp/vendor_name.yaml" <<YAML
grid: {resolution_m: 0.25}
sensor_model: {name: vendor_box, params: {p_hit: 0.9, half_size_m: 1.5}}
YAML
PARMG_PLUGIN_PATH="$tmp/vendor/plugins" "$parmg" map "$seq" --out "$tmp/out_name" --config "$tmp/vendor_name.yaml" \
  > "$tmp/map2.log" 2>&1 || { cat "$tmp/map2.log"; fail "map by name"; }
read occ2 empty2 < <(summary "$tmp/out_name/street/summary.json")
[ "$occ2" -gt $((3 * occ)) ] && [ "$empty2" -eq 0 ] || fail "by name: occupied $occ2 vs $occ, empty $empty2"
# 3. The reference model on the same input marks free space: the map changed because of the plugin.
"$parmg" map "$seq" --out "$tmp/out_ref" --set grid.resolution_m=0.25 > /dev/null 2>&1 || fail "reference map"
read occ3 empty3 < <(summary "$tmp/out_ref/street/summary.json")
[ "$empty3" -gt 1000 ] || fail "reference: empty $empty3"
# 4. Bad params name the file, the model and the key; exit 1.
sed 's/p_hit: 0.9/p_hit: 1.5/' "$tmp/vendor.yaml" > "$tmp/bad.yaml"
if "$parmg" map "$seq" --out "$tmp/out_bad" --config "$tmp/bad.yaml" > "$tmp/bad.log" 2>&1; then fail "bad params accepted"; fi
grep -q "libparmg_vendor_box.so: model 'vendor_box' rejected its params: sensor_model.params.p_hit: must lie in (0.5, 1)" "$tmp/bad.log" \
  || { cat "$tmp/bad.log"; fail "bad params message"; }
echo "sdk: installed, built out of tree, contract kit passed; by path: $occ occupied / $empty empty cells," \
     "by name (3x patch): $occ2 / $empty2, reference model: $occ3 / $empty3"
