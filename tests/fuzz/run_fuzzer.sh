#!/bin/bash
# Runs one libFuzzer target for a bounded time: first every reproducer in regressions/<name>/
# (each a crash found earlier, now fixed), then a campaign of SECONDS from corpus/<name>/ into a
# scratch copy (the committed corpus is not changed). A crash, leak, sanitizer report, timeout
# (10 s per input) or allocation past 2 GB fails the test; the run count is printed.
#   usage: run_fuzzer.sh FUZZER NAME FUZZ_DIR SECONDS [extra libFuzzer flags]
set -eu
fuzzer=$1 name=$2 dir=$3 seconds=$4
shift 4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
if compgen -G "$dir/regressions/$name/*" > /dev/null; then
  "$fuzzer" -timeout=10 -rss_limit_mb=2048 "$dir"/regressions/"$name"/* > "$work/replay" 2>&1 || {
    tail -40 "$work/replay"
    echo "fuzz $name: a regression input fails again"
    exit 1
  }
  grep -c "^Executed" "$work/replay" | sed "s/^/regression inputs replayed: /"
fi
cp -r "$dir/corpus/$name" "$work/corpus"
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
  -artifact_prefix="$work/" "$@" "$work/corpus" > "$work/log" 2>&1 || {
  tail -60 "$work/log"
  for a in "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-*; do
    [ -e "$a" ] && echo "reproducer (base64): $(base64 -w0 "$a")"
  done
  exit 1
}
grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$work/log" | tail -2
echo "fuzz $name: ok"
