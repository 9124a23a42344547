#!/bin/sh
# Runs each fuzz target for SECONDS on stable Rust and prints, per target, the seconds it ran,
# the inputs it executed and the crashes it found (docs/formats.md, "Fuzzing").
#
#   fuzz/run.sh SECONDS TARGET...      (what `make fuzz` runs, after `cargo fuzz build`)
#
# Each target starts from its committed seeds (fuzz/seeds/TARGET, read only) and keeps what it
# learns in fuzz/corpus/TARGET (ignored by git), so a second run goes on from the first. A
# crash, a panic or an input that runs past TIMEOUT seconds stops that target and leaves the
# input in fuzz/artifacts/TARGET/ (`cargo fuzz run TARGET fuzz/artifacts/TARGET/crash-...`
# replays it). RUSTC_BOOTSTRAP=1 lets stable accept the -Z flags cargo-fuzz passes for
# libFuzzer's coverage instrumentation; -s none builds without a sanitizer (safe Rust needs
# none to find panics); -a keeps debug assertions and overflow checks on, so an arithmetic
# overflow is a crash here rather than a wrong number in a release build.
set -u
seconds=$1
shift
timeout=${FUZZ_TIMEOUT:-10}
cd "$(dirname "$0")"
logs=target/fuzz-logs
mkdir -p "$logs"
summary=""
failed=0
for target in "$@"; do
    mkdir -p "corpus/$target" "artifacts/$target"
    before=$(ls "artifacts/$target" | wc -l)
    log="$logs/$target.log"
    echo "fuzz: $target for $seconds s (log: fuzz/$log)"
    start=$(date +%s)
    RUSTC_BOOTSTRAP=1 cargo fuzz run -s none -a "$target" "corpus/$target" "seeds/$target" -- \
        -max_total_time="$seconds" -timeout="$timeout" -print_final_stats=1 >"$log" 2>&1
    status=$?
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    took=$(($(date +%s) - start))
    crashes=$(($(ls "artifacts/$target" | wc -l) - before))
    [ "$status" -ne 0 ] && [ "$crashes" -eq 0 ] && crashes="? (exit $status, see the log)"
    [ "$status" -ne 0 ] && failed=1
    summary="$summary$(printf '%-10s %8s %12s   %s' "$target" "$took" "${runs:-?}" "$crashes")
"
done
echo
printf '%-10s %8s %12s   %s\n' target seconds executions "new crashes"
printf '%s' "$summary"
if [ "$failed" -ne 0 ]; then
    echo "fuzz: a target failed; its input is in fuzz/artifacts/TARGET/ and its log in fuzz/$logs/"
fi
exit "$failed"
