#!/usr/bin/env bash
# tests/fuzz/run_fuzz.sh — `make fuzz`: runs each libFuzzer harness in turn (one process, at
# nice 10: the machine is shared) for a given time, then prints one line per harness: inputs
# executed, libFuzzer's coverage figures (cov: edges, ft: features), corpus size, crashes.
#
# usage: run_fuzz.sh --build BUILD --seconds S [--args "LIBFUZZER OPTIONS"] NAME...
#   New inputs go to BUILD/fuzz/corpus/NAME (the committed seeds tests/fuzz/corpus/NAME are
#   read, never written); a crash is saved as BUILD/fuzz/crash-NAME-*; the full output of each
#   run is BUILD/fuzz/NAME.log.  Exit status 1 when a harness crashed (or did not run).
set -u -o pipefail
BUILD=build
SECONDS_EACH=60
EXTRA=""
NAMES=()
while [ $# -gt 0 ]; do
    case "$1" in
        --build) BUILD="$2"; shift 2 ;;
        --seconds) SECONDS_EACH="$2"; shift 2 ;;
        --args) EXTRA="$2"; shift 2 ;;
        -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
        *) NAMES+=("$1"); shift ;;
    esac
done
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OUT="$BUILD/fuzz"
declare -A MAXLEN=([ilc]=32768 [workpiece]=8192 [burst]=8192)
FAILED=0
ROWS=()
for n in "${NAMES[@]}"; do
    bin="$OUT/fuzz_$n"
    seeds="$ROOT/tests/fuzz/corpus/$n"
    work="$OUT/corpus/$n"
    log="$OUT/$n.log"
    if [ ! -x "$bin" ]; then
        echo "fuzz: $bin not built (make BUILD=$BUILD fuzz-build)" >&2
        FAILED=1
        continue
    fi
    mkdir -p "$work"
    rm -f "$OUT"/crash-"$n"-* "$OUT"/timeout-"$n"-* "$OUT"/oom-"$n"-*
    echo "fuzz: $n for ${SECONDS_EACH} s (log: $log)"
    t0=$(date +%s)
    # shellcheck disable=SC2086
    nice -n 10 "$bin" -max_total_time="$SECONDS_EACH" -print_final_stats=1 -timeout=10 \
        -rss_limit_mb=2048 -max_len="${MAXLEN[$n]:-4096}" \
        -artifact_prefix="$OUT/crash-$n-" $EXTRA "$work" "$seeds" >"$log" 2>&1
    rc=$?
    t1=$(date +%s)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    last=$(grep -E '^#[0-9]+' "$log" | tail -1)
    cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
    ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
    corp=$(sed -n 's/.* corp: \([0-9]*\)\/.*/\1/p' <<<"$last")
    crashes=$(find "$OUT" -maxdepth 1 -name "crash-$n-*" | wc -l)
    [ "$rc" -ne 0 ] && [ "$crashes" -eq 0 ] && crashes="? (exit $rc)"
    [ "$rc" -ne 0 ] && FAILED=1
    secs=$((t1 - t0))
    rate=$(( ${execs:-0} / (secs > 0 ? secs : 1) ))
    ROWS+=("$(printf '%-10s %12s %7s %7s %7s %8s %6s %9s' "$n" "${execs:-?}" "${cov:-?}" \
        "${ft:-?}" "${corp:-?}" "$crashes" "$secs" "$rate")")
done
printf '%-10s %12s %7s %7s %7s %8s %6s %9s\n' harness execs cov ft corpus crashes secs exec/s
printf '%s\n' "${ROWS[@]}"
if [ "$FAILED" -ne 0 ]; then
    echo "fuzz: FAILED (see the logs and crash files in $OUT)" >&2
    exit 1
fi
