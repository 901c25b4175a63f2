#!/bin/bash
# tests/vcan/test-vcan.sh BUILD TOOL: the vcan infrastructure tests (make test-vcan).
# Each case prints "== vcan/<case>: PASS|FAIL" and goes into BUILD/junit/vcan.xml.
#   exchange       frames flow on vcan0 (host-built CAN_RAW program and can-utils, classic + FD),
#                  environment, cwd and the read-write project share work; the path is printed;
#                  (vm) writes outside the shares work in the guest and never reach the host
#   exit-status    a failing command's exit status (7) comes back, with its stdout and stderr
#   dbc-decode     DBC-encoded frames of every message of hil/bus/scara.dbc, sent with cansend during the
#                  exchange run, are read from the candump -L log by python-can and decoded by cantools
#   native-path    (vm path) run-on-vcan inside the guest takes the native path: adds vcan1, sets
#                  vcan0's MTU, brings both up, RUN_ON_VCAN=native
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
PY=${PY:-$PROJECT/.venv/bin/python}
case $PY in /*) ;; *) PY=$PROJECT/$PY ;; esac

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
elapsed() { awk -v a="$(now)" -v b="$1" 'BEGIN { printf "%.2f", a - b }'; }
fail_in() { echo "FAILED: $*" >> "$LOG"; st=FAIL; }

# ---- exchange
LOG=$OUT/exchange.log st=PASS t0=$(now)
rm -f "$OUT/exchange.txt" "$OUT/candump.log" "$OUT/candump.all" "$OUT/dbc-frames.txt"
"$PY" "$HERE/dbc_frames.py" gen "$PROJECT/hil/bus/scara.dbc" "$OUT/dbc-frames.txt" "$OUT/dbc-expected.json" > "$OUT/dbc-gen.log" 2>&1 ||
	echo "dbc_frames.py gen failed: $(cat "$OUT/dbc-gen.log")" >&2
token="tok-$$-$RANDOM"
(cd "$OUT" && VCAN_TEST_TOKEN=$token VCAN_TEST_EXPECT=$token VCAN_TEST_CWD=$OUT \
	"$RUN" "${RWARGS[@]}" "$HERE/guest-exchange.sh" "$OUT" "$TOOL" 1000 50 "$OUT/dbc-frames.txt") > "$LOG" 2>&1
rc=$?
[ $rc = 0 ] || fail_in "exit status $rc, expected 0"
grep -q "^run-on-vcan: SocketCAN path: $expect " "$LOG" || fail_in "no 'run-on-vcan: SocketCAN path: $expect' line"
# the results were written by the command into the read-write share: the host reads them here
[ -f "$OUT/exchange.txt" ] || fail_in "the command's results ($OUT/exchange.txt) did not reach the host"
for c in env token cwd mtu raw candump dbc fd; do
	grep -q "^check $c: ok" "$OUT/exchange.txt" 2> /dev/null || fail_in "check '$c' did not pass"
done
if [ "$expect" = vm ]; then
	grep -q "^check overlay: ok" "$OUT/exchange.txt" 2> /dev/null || fail_in "check 'overlay' did not pass"
	[ ! -e "/var/tmp/vcan-overlay-$token" ] || fail_in "a write outside the rw shares reached the host (/var/tmp/vcan-overlay-$token)"
fi
grep -q "^check env: ok (RUN_ON_VCAN=$expect)" "$OUT/exchange.txt" 2> /dev/null || fail_in "RUN_ON_VCAN is not $expect"
[ "$(wc -l < "$OUT/candump.log" 2> /dev/null)" = 50 ] || fail_in "the host sees no 50-frame candump log"
record exchange $st "$(elapsed "$t0")" "$LOG"

# ---- dbc-decode: the frames recorded on vcan0, read by python-can and decoded by cantools
LOG=$OUT/dbc-decode.log st=PASS t0=$(now)
cat "$OUT/dbc-gen.log" > "$LOG"
"$PY" "$HERE/dbc_frames.py" check "$PROJECT/hil/bus/scara.dbc" "$OUT/candump.all" "$OUT/dbc-expected.json" >> "$LOG" 2>&1 ||
	fail_in "the DBC frames in $OUT/candump.all were not all decoded as sent"
grep -q ', 0 problems$' "$LOG" || fail_in "no clean decode summary"
record dbc-decode $st "$(elapsed "$t0")" "$LOG"

# ---- exit-status: the failing command's status, stdout and stderr come back
LOG=$OUT/exit-status.log st=PASS t0=$(now)
# (vm path: the same boot also runs run-on-vcan inside the guest, whose kernel has CAN: the
# native path, for real: it must add vcan1, change vcan0's MTU from 72 to 16 and run there)
rm -f "$OUT/native.txt" "$OUT/native.err"
nested=:
[ "$expect" = vm ] && nested='"$1" --iface vcan0 --iface vcan1 --mtu 16 bash -c "echo RUN_ON_VCAN=\$RUN_ON_VCAN; ip link show vcan0; ip link show vcan1" > "$2/native.txt" 2> "$2/native.err"'
"$RUN" "${RWARGS[@]}" bash -c "$nested; "'echo to-stdout; echo to-stderr >&2; exit 7' nested "$RUN" "$OUT" > "$LOG.out" 2> "$LOG.err"
rc=$?
cat "$LOG.out" "$LOG.err" > "$LOG"
[ $rc = 7 ] || fail_in "exit status $rc, expected 7"
grep -qx to-stdout "$LOG.out" || fail_in "the command's stdout did not come through"
grep -qx to-stderr "$LOG.err" || fail_in "the command's stderr did not come through"
grep -q "^run-on-vcan: SocketCAN path: $expect " "$LOG.err" || fail_in "no 'SocketCAN path: $expect' line on stderr"
record exit-status $st "$(elapsed "$t0")" "$LOG"

# ---- native-path (vm path only): run-on-vcan's native path inside the guest, from the run above
if [ "$expect" = vm ]; then
	LOG=$OUT/native-path.log st=PASS t0=$(now)
	cat "$OUT/native.txt" "$OUT/native.err" > "$LOG" 2>&1
	grep -q '^run-on-vcan: SocketCAN path: native (kernel .* has CAN); interfaces vcan0 vcan1 (mtu 16)' "$OUT/native.err" ||
		fail_in "no 'SocketCAN path: native' line for vcan0 vcan1 (mtu 16)"
	grep -q '^run-on-vcan: vcan0 has mtu 72; setting 16' "$OUT/native.err" || fail_in "vcan0's MTU was not changed"
	grep -qx 'RUN_ON_VCAN=native' "$OUT/native.txt" || fail_in "RUN_ON_VCAN is not native"
	for i in vcan0 vcan1; do
		grep -E "^[0-9]+: $i: <[^>]*\bUP\b[^>]*> mtu 16 " "$OUT/native.txt" > /dev/null || fail_in "$i is not up with mtu 16"
	done
	record native-path $st "$(elapsed "$t0")" "$LOG"
fi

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
if [ "$expect" = vm ]; then
	bad "VCAN_MODE=native, but this kernel \(.*\) has no CAN: socket\(AF_CAN, SOCK_RAW, CAN_RAW\)" env VCAN_MODE=native "$RUN"
fi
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
	awk -v e="$e" 'BEGIN { exit !(e < 15) }' || fail_in "took $e s to kill a guest with a 1 s timeout"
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
