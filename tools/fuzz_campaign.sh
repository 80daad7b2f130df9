#!/bin/bash
# A long libFuzzer campaign over the sanitizer tree's targets (not part of CI): each target runs
# until it has executed RUNS inputs in all or spent SECONDS in this call, from a corpus kept under
# DIR/<name>/ (seeded from tests/fuzz/corpus/<name>/ on the first call), so a campaign stopped or
# timed out resumes where it was. Every call appends "<name> <executed> <seconds> <ok|finding>" to
# DIR/counts.txt and prints each target's total. A finding (crash, leak, sanitizer report, timeout
# of 10 s, 2 GB) stops that target and keeps its reproducer in DIR/artifacts/.
#   usage: tools/fuzz_campaign.sh [--runs N] [--seconds S] [--jobs J] [--dir DIR] [name ...]
#   (the sanitizer tree must be built: cmake -S tests/fuzz -B build/sanitize ... && cmake --build build/sanitize)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=1000000 seconds=3600 jobs=1 dir=build/fuzz_campaign
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --dir) dir=$2; shift 2 ;;
    --*) echo "fuzz_campaign.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(bop_results camera depth_png ply scene_gt weights)
mkdir -p "$dir/artifacts"
touch "$dir/counts.txt"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

done_so_far() {  # total executed inputs of a target over earlier calls
  awk -v n="$1" '$1 == n { s += $2 } END { print s + 0 }' "$dir/counts.txt"
}

campaign() {
  local name=$1 fuzzer=build/sanitize/fuzz_$1
  [ -x "$fuzzer" ] || { echo "$name: $fuzzer is not built"; return 1; }
  local left=$((runs - $(done_so_far "$name")))
  [ "$left" -gt 0 ] || return 0
  if [ ! -d "$dir/$name" ]; then cp -r "tests/fuzz/corpus/$name" "$dir/$name"; fi
  local start=$SECONDS status=ok
  nice -n 15 "$fuzzer" -runs="$left" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$dir/artifacts/$name-" "$dir/$name" > "$dir/$name.log" 2>&1 || status=finding
  local executed
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$dir/$name.log" | tail -1)
  echo "$name ${executed:-0} $((SECONDS - start)) $status" >> "$dir/counts.txt"
  [ "$status" = ok ] || { tail -30 "$dir/$name.log"; return 1; }
}

export -f campaign done_so_far
export runs seconds dir
failed=0
printf '%s\n' "${names[@]}" | xargs -P "$jobs" -I{} bash -c 'campaign {}' || failed=1
printf '\n%-12s %12s %10s  %s\n' target executed seconds result
for n in "${names[@]}"; do
  awk -v n="$n" '$1 == n { e += $2; s += $3; if ($4 != "ok") r = "FINDING" } END {
    printf "%-12s %12d %10d  %s\n", n, e, s, (r ? r : (e >= '"$runs"' ? "done" : "partial")) }' "$dir/counts.txt"
done
exit $failed
