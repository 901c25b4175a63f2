#!/bin/bash
# Runs under tools/vcan/run-on-vcan; called by tests/vcan/test-hil-vcan.sh.
#   guest-hil.sh OUT BUILD SCENARIO
# 1. candump -L on vcan0 in parallel (OUT/vcan0.candump) with the session on socketcan:vcan0 (OUT/can)
# 2. the same scenario over the LCM tunnel on the same (guest) machine (OUT/lcm)
# 3. (below, after 4) canplayer replays the session's candump log onto vcan0 while candump records it
#    (OUT/replay.candump)
# 5. (last) canplayer replays the LCM session's log (interface lcm0) onto vcan0 (vcan0=lcm0) while
#    candump records it (OUT/replay-lcm.candump); python-can and cantools read the capture here
#    (tests/vcan/replay_check.py, OUT/replay-lcm.check)
set -u
OUT=$1 B=$2 SC=$3
settle() { # wait (at most 30 s) until FILE has not grown for a second: candump has drained its socket
	local last=-1 now i
	for ((i = 0; i < 30; i++)); do
		now=$(stat -c %s "$1" 2> /dev/null || echo 0)
		[ "$now" = "$last" ] && return 0
		last=$now
		sleep 1
	done
}
candump -L -r 4194304 vcan0 > "$OUT/vcan0.candump" 2> "$OUT/vcan0.candump.err" &
cpid=$!
sleep 0.5
hil/run "$SC" --build "$B" --no-build --out "$OUT/can" --force > "$OUT/can.out" 2>&1
echo "can $?" >> "$OUT/status"
settle "$OUT/vcan0.candump"
kill $cpid
wait $cpid 2> /dev/null
hil/run "$SC" --transport lcm --build "$B" --no-build --out "$OUT/lcm" --force > "$OUT/lcm.out" 2>&1
echo "lcm $?" >> "$OUT/status"
# canplayer sends the log's 20 000 frames about as fast as it can (its timestamps are µs apart):
# a 64 MiB receive buffer keeps candump from overflowing while it waits for the one vCPU
# 4. the same session again, with two malformed frames injected with cansend once the bus runs:
#    an FT_Data (184) frame whose CRC is wrong and a frame with an id the DBC does not define (555)
hil/run "$SC" --build "$B" --no-build --out "$OUT/inject" --force > "$OUT/inject.out" 2>&1 &
rpid=$!
if candump -n 1 -T 180000 vcan0,080:7FF > "$OUT/inject.first-sync" 2>&1; then
	sleep 1
	cansend vcan0 184##10011223344556677 && echo "injected bad-crc" >> "$OUT/inject.sent"
	cansend vcan0 555##10011223344556677 && echo "injected unknown-id" >> "$OUT/inject.sent"
fi
wait $rpid
echo "inject $?" >> "$OUT/status"
# candump ends by itself after as many frames as the log has (or 20 s without a frame)
n=$(grep -c . "$OUT/can/bus.candump")
candump -L -r 67108864 -n "$n" -T 20000 vcan0 > "$OUT/replay.candump" 2> /dev/null &
cpid=$!
sleep 0.5
canplayer -I "$OUT/can/bus.candump" > "$OUT/replay.out" 2>&1
echo "replay $?" >> "$OUT/status"
wait $cpid 2> /dev/null
# 5. a log recorded without CAN (the tunnel's, interface lcm0) onto vcan0, at its own pace (its
#    stamps are the session's wall-clock time base + simulated time: 1 ms per tick)
n=$(grep -c . "$OUT/lcm/bus.candump")
candump -L -r 67108864 -n "$n" -T 20000 vcan0 > "$OUT/replay-lcm.candump" 2> /dev/null &
cpid=$!
sleep 0.5
canplayer -I "$OUT/lcm/bus.candump" vcan0=lcm0 > "$OUT/replay-lcm.out" 2>&1
echo "replay-lcm $?" >> "$OUT/status"
wait $cpid 2> /dev/null
"${HIL_PYTHON:-python3}" tests/vcan/replay_check.py replay hil/bus/scara.dbc "$OUT/lcm/bus.candump" \
	"$OUT/replay-lcm.candump" > "$OUT/replay-lcm.check" 2>&1
echo "replay-lcm-check $?" >> "$OUT/status"
exit 0
