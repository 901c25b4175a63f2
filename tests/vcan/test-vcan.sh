#!/bin/bash
# tests/vcan/test-vcan.sh BUILD TOOL: the vcan infrastructure tests (make test-vcan).
# Each case prints "== vcan/<case>: PASS|FAIL" and goes into BUILD/junit/vcan.xml.
#   exchange       frames flow on vcan0 (host-built CAN_RAW program and can-utils, classic + FD),
#                  environment, cwd and the read-write project share work; the path is printed
#   exit-status    a failing command's exit status (7) comes back, with its stdout and stderr
#   bad-options    a bad --mtu, a missing --rw folder and a bad VCAN_MODE are refused with a
#                  message naming the value, before anything boots (exit status 125)
#   timeout        (vm path only) a guest that does not finish in time is killed: exit status 124
set -u
BUILD=$1 TOOL=$2
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
PROJECT=$(cd "$HERE/../.." && pwd)
RUN=$PROJECT/tools/vcan/run-on-vcan
mkdir -p "$BUILD/tests/vcan" "$BUILD/junit"
OUT=$(cd "$BUILD/tests/vcan" && pwd -P)
TOOL=$(cd "$(dirname "$TOOL")" && pwd -P)/$(basename "$TOOL")
RWARGS=(--rw "$PROJECT")
case $OUT/ in "$(cd "$PROJECT" && pwd -P)"/*) ;; *) RWARGS+=(--rw "$OUT") ;; esac
export VM_TIMEOUT=${VM_TIMEOUT:-180}

# which path must be used: the same probe as run-on-vcan, done independently here
if python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)' 2> /dev/null; then
	expect=native
else
	expect=vm
fi
[ -n "${VCAN_MODE:-}" ] && [ "$VCAN_MODE" != auto ] && expect=$VCAN_MODE

CASES=()
failed=0
xml_escape() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g' | tr -cd '\11\12\15\40-\176'; }
record() { # name status(PASS|FAIL) seconds message-file
	local name=$1 st=$2 secs=$3 msg=$4
	echo "== vcan/$name: $st (${secs} s)"
	if [ "$st" = PASS ]; then
		CASES+=("<testcase classname=\"vcan\" name=\"$name\" time=\"$secs\"/>")
	else
		failed=$((failed + 1))
		echo "---- output of vcan/$name ----"
		cat "$msg"
		echo "----"
		CASES+=("<testcase classname=\"vcan\" name=\"$name\" time=\"$secs\"><failure message=\"vcan/$name failed\">$(tail -c 20000 "$msg" | xml_escape)</failure></testcase>")
	fi
}
now() { date +%s.%N; }
elapsed() { printf '%.2f' "$(echo "$(now) - $1" | bc)"; }
fail_in() { echo "FAILED: $*" >> "$LOG"; st=FAIL; }

# ---- exchange
LOG=$OUT/exchange.log st=PASS t0=$(now)
rm -f "$OUT/exchange.txt" "$OUT/candump.log"
token="tok-$$-$RANDOM"
(cd "$OUT" && VCAN_TEST_TOKEN=$token VCAN_TEST_EXPECT=$token VCAN_TEST_CWD=$OUT \
	"$RUN" "${RWARGS[@]}" "$HERE/guest-exchange.sh" "$OUT" "$TOOL" 1000 50) > "$LOG" 2>&1
rc=$?
[ $rc = 0 ] || fail_in "exit status $rc, expected 0"
grep -q "^run-on-vcan: SocketCAN path: $expect " "$LOG" || fail_in "no 'run-on-vcan: SocketCAN path: $expect' line"
# the results were written by the command into the read-write share: the host reads them here
[ -f "$OUT/exchange.txt" ] || fail_in "the command's results ($OUT/exchange.txt) did not reach the host"
for c in env token cwd mtu raw candump fd; do
	grep -q "^check $c: ok" "$OUT/exchange.txt" 2> /dev/null || fail_in "check '$c' did not pass"
done
grep -q "^check env: ok (RUN_ON_VCAN=$expect)" "$OUT/exchange.txt" 2> /dev/null || fail_in "RUN_ON_VCAN is not $expect"
[ "$(wc -l < "$OUT/candump.log" 2> /dev/null)" = 50 ] || fail_in "the host sees no 50-frame candump log"
record exchange $st "$(elapsed "$t0")" "$LOG"

# ---- exit-status: the failing command's status, stdout and stderr come back
LOG=$OUT/exit-status.log st=PASS t0=$(now)
"$RUN" "${RWARGS[@]}" bash -c 'echo to-stdout; echo to-stderr >&2; exit 7' > "$LOG.out" 2> "$LOG.err"
rc=$?
cat "$LOG.out" "$LOG.err" > "$LOG"
[ $rc = 7 ] || fail_in "exit status $rc, expected 7"
grep -qx to-stdout "$LOG.out" || fail_in "the command's stdout did not come through"
grep -qx to-stderr "$LOG.err" || fail_in "the command's stderr did not come through"
grep -q "^run-on-vcan: SocketCAN path: $expect " "$LOG.err" || fail_in "no 'SocketCAN path: $expect' line on stderr"
record exit-status $st "$(elapsed "$t0")" "$LOG"

# ---- bad-options: refused before anything runs, the message names the value
LOG=$OUT/bad-options.log st=PASS t0=$(now)
: > "$LOG"
bad() { # expected-message-regex args...
	local re=$1
	shift
	"$@" true >> "$LOG" 2>&1
	local r=$?
	[ $r = 125 ] || fail_in "'$*': exit status $r, expected 125"
	tail -n 1 "$LOG" | grep -qE "$re" || fail_in "'$*': message does not match '$re'"
}
bad "mtu '50': expected 16 \(classic CAN\) or 72" "$RUN" --mtu 50
bad "read-write share '/nonexistent-vcan-dir' is not a folder" env VCAN_MODE=vm "$RUN" --rw /nonexistent-vcan-dir
bad "VCAN_MODE='sideways': expected auto, native or vm" env VCAN_MODE=sideways "$RUN"
bad "interface name 'bad name!'" "$RUN" --iface 'bad name!'
bad "timeout 'soon': expected a positive whole number" env VCAN_MODE=vm "$RUN" --timeout soon
record bad-options $st "$(elapsed "$t0")" "$LOG"

# ---- timeout (the vm path): a guest that cannot finish in 1 s is killed, status 124
if [ "$expect" = vm ]; then
	LOG=$OUT/timeout.log st=PASS t0=$(now)
	"$RUN" --timeout 1 "${RWARGS[@]}" sleep 30 > "$LOG" 2>&1
	rc=$?
	[ $rc = 124 ] || fail_in "exit status $rc, expected 124"
	grep -q "did not finish within 1 s and was killed" "$LOG" || fail_in "no timeout message"
	grep -q "guest console" "$LOG" || fail_in "the guest's console log was not shown"
	e=$(elapsed "$t0")
	[ "$(echo "$e < 15" | bc)" = 1 ] || fail_in "took $e s to kill a guest with a 1 s timeout"
	record timeout $st "$e" "$LOG"
fi

{
	echo '<?xml version="1.0" encoding="UTF-8"?>'
	echo "<testsuite name=\"vcan\" tests=\"${#CASES[@]}\" failures=\"$failed\">"
	printf '%s\n' "${CASES[@]}"
	echo "</testsuite>"
} > "$BUILD/junit/vcan.xml"
echo "vcan: ${#CASES[@]} cases, $failed failed (path: $expect)"
exit $((failed > 0))
