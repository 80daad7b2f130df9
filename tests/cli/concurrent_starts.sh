#!/bin/bash
# Four vkpose processes started together on one empty cache directory: all give the pose of a
# run without any cache, and the pipeline cache they leave is whole (each writer replaces it
# atomically): a fifth run loads it, no temporary file remains, and it gives the same pose.
#   usage: concurrent_starts.sh VKPOSE EXAMPLE_DIR
set -u
vkpose=$1 example=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run=(estimate --model "$example/model.vkpw" --depth "$example/depth.png" --camera "$example/camera.json")
fail() { echo "FAIL: $*"; exit 1; }
pose() { /usr/bin/python3 -c "import json,sys; o=json.load(open(sys.argv[1]))['objects']; print(json.dumps([(x['found'], x['R'], x['t']) for x in o]))" "$1"; }
VKPOSE_NO_PIPELINE_CACHE=1 "$vkpose" "${run[@]}" > "$tmp/alone.json" || fail "the run without a cache failed"
want=$(pose "$tmp/alone.json")
for i in 1 2 3 4; do
  XDG_CACHE_HOME=$tmp/cache "$vkpose" "${run[@]}" > "$tmp/p$i.json" 2> "$tmp/p$i.err" &
done
failed=0
for job in $(jobs -p); do wait "$job" || failed=1; done
[ $failed -eq 0 ] || { cat "$tmp"/p*.err; fail "a concurrent run failed"; }
for i in 1 2 3 4; do [ "$(pose "$tmp/p$i.json")" = "$want" ] || fail "process $i gave another pose"; done
ls -a "$tmp/cache/vkpose" | grep -q tmp && fail "a temporary cache file was left: $(ls -a "$tmp/cache/vkpose")"
XDG_CACHE_HOME=$tmp/cache VKPOSE_STARTUP_TRACE=1 "$vkpose" "${run[@]}" > "$tmp/p5.json" 2> "$tmp/p5.err" || fail "the fifth run failed"
grep -q "pipeline cache .*: loaded" "$tmp/p5.err" || { cat "$tmp/p5.err"; fail "the fifth run did not load the cache"; }
[ "$(pose "$tmp/p5.json")" = "$want" ] || fail "the run from the cache gave another pose"
echo "4 concurrent starts, then a run from their cache: the same pose; $(grep -o 'pipeline cache .*' "$tmp/p5.err")"
