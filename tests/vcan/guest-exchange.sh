#!/bin/bash
# Runs under tools/vcan/run-on-vcan (natively or in the guest); called by tests/vcan/test-vcan.sh.
#   guest-exchange.sh OUTDIR TOOL N NC [FRAMES]
# Checks, each printed as "check NAME: ok|FAILED ...", writing OUTDIR/exchange.txt (read by the host):
#   env/cwd:   RUN_ON_VCAN is native|vm, VCAN_TEST_TOKEN came through, the cwd is the caller's
#   overlay:   (vm path) a file can be written outside the read-write shares (discarded at the end)
#   raw:       N classic frames from the host-built CAN_RAW TOOL are received, in order, by TOOL
#   candump:   NC frames sent with cansend are recorded by candump -L on vcan0 (OUTDIR/candump.log)
#   dbc:       (with FRAMES) every line of FRAMES is sent with cansend (recorded, decoded by the host)
#   fd:        a 64-byte CAN FD frame sent with cansend arrives intact at candump
set -u
OUT=$1 TOOL=$2 N=$3 NC=$4 FRAMES=${5:-}
res=$OUT/exchange.txt
: > "$res"
fails=0
check() { # name ok|FAILED detail
	echo "check $1: $2${3:+ ($3)}" | tee -a "$res"
	[ "$2" = ok ] || fails=$((fails + 1))
}
bounded_wait() { # file pattern tenths-of-a-second: wait until the file has a line matching pattern
	local i=0
	until grep -q "$2" "$1" 2> /dev/null; do
		i=$((i + 1))
		[ $i -le "$3" ] || return 1
		sleep 0.1
	done
}

case ${RUN_ON_VCAN:-} in
native | vm) check env ok "RUN_ON_VCAN=$RUN_ON_VCAN" ;;
*) check env FAILED "RUN_ON_VCAN='${RUN_ON_VCAN:-}'" ;;
esac
[ "${VCAN_TEST_TOKEN:-}" = "$VCAN_TEST_EXPECT" ] && check token ok || check token FAILED "VCAN_TEST_TOKEN='${VCAN_TEST_TOKEN:-}'"
[ "$(pwd -P)" = "$VCAN_TEST_CWD" ] && check cwd ok "$(pwd -P)" || check cwd FAILED "cwd $(pwd -P), expected $VCAN_TEST_CWD"
if [ "${RUN_ON_VCAN:-}" = vm ]; then
	# the host root is under a tmpfs overlay: a write outside the rw shares works here and is
	# discarded (the host checks that the file never appears)
	f=/var/tmp/vcan-overlay-${VCAN_TEST_TOKEN:-x}
	echo x > "$f" && [ -f "$f" ] && check overlay ok "$f written in the guest" || check overlay FAILED "cannot write $f"
fi
ip -d link show vcan0 | grep -q 'mtu 72' && check mtu ok || check mtu FAILED "$(ip -d link show vcan0 | head -n1)"

# host-built CAN_RAW sender -> host-built CAN_RAW receiver
"$TOOL" recv vcan0 "$N" 3000 > "$OUT/recv.txt" 2>&1 &
rpid=$!
if bounded_wait "$OUT/recv.txt" listening 100; then
	"$TOOL" send vcan0 "$N" > "$OUT/send.txt" 2>&1
	wait $rpid
	rrc=$?
	[ $rrc = 0 ] && check raw ok "$(tail -n1 "$OUT/recv.txt")" || check raw FAILED "$(tr '\n' ' ' < "$OUT/recv.txt")"
else
	kill $rpid 2> /dev/null
	check raw FAILED "receiver did not start: $(cat "$OUT/recv.txt")"
fi

# cansend -> candump -L: a warm-up frame until candump has it, then N frames, then an end marker
candump -L vcan0 > "$OUT/candump.all" 2> "$OUT/candump.err" &
cpid=$!
i=0
until grep -q ' 7FF#' "$OUT/candump.all" 2> /dev/null || [ $i -ge 100 ]; do
	cansend vcan0 7FF#00
	sleep 0.1
	i=$((i + 1))
done
for ((k = 0; k < NC; k++)); do
	cansend vcan0 "$(printf '123#%08X%02X' "$k" $((k & 255)))" || break
done
if [ -n "$FRAMES" ]; then
	nd=0
	while read -r fr; do cansend vcan0 "$fr" && nd=$((nd + 1)); done < "$FRAMES"
	check dbc ok "$nd DBC frames sent"
fi
cansend vcan0 '123##1'"$(printf '%02X' $(seq 0 63) | tr -d ' ')"
cansend vcan0 7FE#00
bounded_wait "$OUT/candump.all" ' 7FE#' 100
kill $cpid 2> /dev/null
wait $cpid 2> /dev/null
grep -E ' 123#[0-9A-F]' "$OUT/candump.all" > "$OUT/candump.log"
got=$(wc -l < "$OUT/candump.log")
wrong=0
k=0
while read -r _ts _if frame; do
	[ "$frame" = "$(printf '123#%08X%02X' "$k" $((k & 255)))" ] || wrong=$((wrong + 1))
	k=$((k + 1))
done < "$OUT/candump.log"
[ "$got" = "$NC" ] && [ $wrong = 0 ] && check candump ok "$got frames" || check candump FAILED "$got of $NC frames, $wrong not as sent; $(cat "$OUT/candump.err")"
# the received flags are 5 on kernels that mark FD frames with CANFD_FDF (0x04), else 1 (BRS)
fd=$(grep -cE ' 123##[15]'"$(printf '%02X' $(seq 0 63) | tr -d ' ')"'$' "$OUT/candump.all")
[ "$fd" = 1 ] && check fd ok "64-byte CAN FD frame" || check fd FAILED "CAN FD frame seen $fd times"
echo "fails $fails" >> "$res"
exit $((fails > 0))
