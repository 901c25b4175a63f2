#!/bin/bash
# tests/vcan/test-hil-vcan.sh BUILD (make test-hil-vcan): issue 7's HIL session on SocketCAN vcan0,
# through tools/vcan/run-on-vcan (natively or in the guest; one run of tests/vcan/guest-hil.sh).
# Cases (JUnit in BUILD/junit/hil-vcan.xml):
#   session      the session of tests/vcan/hil-short.toml on socketcan:vcan0 passed its checks, its
#                report names the transport socketcan:vcan0, the E2E counters (CRC, alive, stale,
#                lost) are 0 and no tick is missing
#   both-ways    candump -L on vcan0 in parallel saw the controller's frames (SYNC 080, Drive_Command
#                200) and the plant's (182, 183, 184), one SYNC per tick
#   same-as-lcm  the same scenario over the LCM tunnel, on the same machine (in the guest when the
#                session ran there), gives the same telemetry and truth content hash (bit for bit,
#                without wall-clock fields and log timestamps)
#   decode       `cantools decode` with hil/bus/scara.dbc decodes every frame of the session's
#                candump log and of the parallel capture
#   malformed    the session again with a bad-CRC FT_Data frame and an unknown-id frame injected with
#                cansend once SYNCs flow: both are counted (CRC error, malformed), no fault latches,
#                the repetition completes
#   replay       canplayer replays the session's candump log onto vcan0: a capture of the replay
#                has the same frames, in order
#   replay-lcm   canplayer replays the LCM tunnel session's log (interface lcm0, mapped vcan0=lcm0)
#                onto vcan0; in the guest, python-can and cantools read candump's capture: the same
#                frames in order, all decoded, stamps never decreasing and at the log's pace, SYNC
#                counters 1..240, every node pre-operational -> operational -> stopped
#   same-candump the lockstep candump logs of the vcan0 and the LCM session: the same frames (the
#                interface aside), every stamp shifted by one constant (their time bases)
set -u
BUILD=$1
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
PROJECT=$(cd "$HERE/../.." && pwd)
PY=${PY:-$PROJECT/.venv/bin/python}
case $PY in /*) ;; *) PY=$PROJECT/$PY ;; esac
mkdir -p "$BUILD/tests/hil-vcan" "$BUILD/junit"
OUT=$(cd "$BUILD/tests/hil-vcan" && pwd -P)
B=$(cd "$BUILD" && pwd -P)
SC=$HERE/hil-short.toml
RWARGS=(--rw "$PROJECT")
case $OUT/ in "$(cd "$PROJECT" && pwd -P)"/*) ;; *) RWARGS+=(--rw "$OUT") ;; esac

CASES=() failed=0
xml_escape() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g' | tr -cd '\11\12\15\40-\176'; }
record() { # name log
	if [ "$st" = PASS ]; then
		echo "== hil-vcan/$1: PASS"
		CASES+=("<testcase classname=\"hil-vcan\" name=\"$1\"/>")
	else
		failed=$((failed + 1))
		echo "== hil-vcan/$1: FAIL"
		cat "$2"
		CASES+=("<testcase classname=\"hil-vcan\" name=\"$1\"><failure message=\"hil-vcan/$1 failed\">$(tail -c 20000 "$2" | xml_escape)</failure></testcase>")
	fi
}
fail_in() { echo "FAILED: $*" >> "$LOG"; st=FAIL; }
field() { # report.json python-expression
	"$PY" -c "import json,sys; r=json.load(open(sys.argv[1])); print($2)" "$1" 2> /dev/null
}

rm -rf "$OUT"/* 2> /dev/null
t0=$(date +%s)
(cd "$PROJECT" && HIL_PYTHON=$PY VM_TIMEOUT=${VM_TIMEOUT:-900} tools/vcan/run-on-vcan "${RWARGS[@]}" \
	"$HERE/guest-hil.sh" "$OUT" "$B" "$SC") > "$OUT/run.log" 2>&1
rc=$?
echo "hil-vcan: run-on-vcan exit status $rc, $(($(date +%s) - t0)) s wall; $(grep -m1 'SocketCAN path' "$OUT/run.log")"

# ---- session
LOG=$OUT/session.log st=PASS
cat "$OUT/run.log" "$OUT/can.out" > "$LOG" 2> /dev/null
[ $rc = 0 ] || fail_in "run-on-vcan exit status $rc"
grep -qx 'can 0' "$OUT/status" 2> /dev/null || fail_in "the socketcan session did not pass ($(grep can "$OUT/status" 2> /dev/null))"
R=$OUT/can/report.json
[ "$(field "$R" "r['transport']")" = socketcan:vcan0 ] || fail_in "report transport is '$(field "$R" "r['transport']")'"
[ "$(field "$R" "r['passed']")" = True ] || fail_in "report says not passed"
for k in gaps frames_lost crc_errors stale_frames alive_errors; do
	[ "$(field "$R" "r['telemetry']['$k']")" = 0 ] || fail_in "telemetry $k = $(field "$R" "r['telemetry']['$k']"), expected 0"
done
ticks=$(field "$R" "r['telemetry']['ticks']")
[ "${ticks:-0}" -gt 100 ] || fail_in "only '${ticks}' ticks"
record session "$LOG"

# ---- both-ways: the parallel capture on vcan0
LOG=$OUT/both-ways.log st=PASS
: > "$LOG"
for id in 080 200 182 183 184; do
	n=$(grep -c " vcan0 $id#" "$OUT/vcan0.candump" 2> /dev/null)
	echo "id $id: ${n:-0} frames" >> "$LOG"
	[ "${n:-0}" -gt 100 ] || fail_in "frames with id $id on vcan0: ${n:-0}"
done
nsync=$(grep -c ' vcan0 080#' "$OUT/vcan0.candump" 2> /dev/null)
[ "${nsync:-0}" = "${ticks:-x}" ] || fail_in "SYNC frames on vcan0: ${nsync:-0}, session ticks: ${ticks:-?}"
record both-ways "$LOG"

# ---- same-as-lcm
LOG=$OUT/same-as-lcm.log st=PASS
cat "$OUT/lcm.out" > "$LOG" 2> /dev/null
grep -qx 'lcm 0' "$OUT/status" 2> /dev/null || fail_in "the LCM session did not pass"
"$PY" "$HERE/compare_telemetry.py" "$OUT/can" "$OUT/lcm" >> "$LOG" 2>&1 || fail_in "telemetry/truth fields differ (above)"
hc=$(field "$OUT/can/report.json" "r['telemetry']['content_hash']")
hl=$(field "$OUT/lcm/report.json" "r['telemetry']['content_hash']")
echo "content hash socketcan $hc, lcm $hl" >> "$LOG"
[ "$(field "$OUT/lcm/report.json" "r['transport']")" != socketcan:vcan0 ] || fail_in "the comparison session did not use LCM"
[ -n "$hc" ] && [ "$hc" != None ] && [ "$hc" = "$hl" ] || fail_in "telemetry differs between socketcan:vcan0 and the LCM tunnel"
record same-as-lcm "$LOG"

# ---- decode: cantools decode of every logged frame
LOG=$OUT/decode.log st=PASS
: > "$LOG"
for f in "$OUT/can/bus.candump" "$OUT/vcan0.candump"; do
	n=$(grep -c . "$f" 2> /dev/null)
	"$PY" -m cantools decode --single-line "$PROJECT/hil/bus/scara.dbc" < "$f" > "$f.decoded" 2>> "$LOG"
	ok=$(grep -cE ' :: [A-Za-z_][A-Za-z0-9_]*\(' "$f.decoded")
	echo "$f: $n frames, $ok decoded" >> "$LOG"
	[ "${n:-0}" -gt 100 ] && [ "$ok" = "$n" ] || {
		fail_in "$f: $ok of ${n:-0} frames decoded"
		grep -vE ' :: [A-Za-z_][A-Za-z0-9_]*\(' "$f.decoded" | head -5 >> "$LOG"
	}
done
record decode "$LOG"

# ---- replay
LOG=$OUT/replay.log st=PASS
cat "$OUT/replay.out" > "$LOG" 2> /dev/null
grep -qx 'replay 0' "$OUT/status" 2> /dev/null || fail_in "canplayer failed"
# frames as ID#data, CAN FD flags without FDF (0x04): the kernel sets it on received FD frames
# (candump shows ##5 for the logged ##1)
norm() { cut -d' ' -f3 "$1" | sed -e 's/##4/##0/' -e 's/##5/##1/' -e 's/##6/##2/' -e 's/##7/##3/' \
	-e 's/##C/##8/' -e 's/##D/##9/' -e 's/##E/##A/' -e 's/##F/##B/'; }
norm "$OUT/can/bus.candump" > "$OUT/replay.want" 2> /dev/null
norm "$OUT/replay.candump" > "$OUT/replay.got" 2> /dev/null
echo "frames: session log $(wc -l < "$OUT/replay.want"), replay capture $(wc -l < "$OUT/replay.got")" >> "$LOG"
[ -s "$OUT/replay.want" ] && cmp -s "$OUT/replay.want" "$OUT/replay.got" || fail_in "the replayed frames differ from the log ($(diff "$OUT/replay.want" "$OUT/replay.got" | head -3 | tr '\n' ' '))"
record replay "$LOG"

# ---- replay-lcm: a log recorded without CAN, replayed onto vcan0 and read there
LOG=$OUT/replay-lcm.log st=PASS
cat "$OUT/replay-lcm.out" "$OUT/replay-lcm.check" > "$LOG" 2> /dev/null
grep -qx 'replay-lcm 0' "$OUT/status" 2> /dev/null || fail_in "canplayer vcan0=lcm0 failed"
grep -qx 'replay-lcm-check 0' "$OUT/status" 2> /dev/null || fail_in "replay_check.py found problems (above)"
grep -q ', 0 problems$' "$OUT/replay-lcm.check" 2> /dev/null || fail_in "no clean replay_check summary"
grep -q ' lcm0 ' "$OUT/lcm/bus.candump" 2> /dev/null || fail_in "the LCM session's log has no lcm0 lines"
record replay-lcm "$LOG"

# ---- same-candump: lockstep logs of one scenario on vcan0 and over the tunnel
LOG=$OUT/same-candump.log st=PASS
"$PY" "$HERE/replay_check.py" same "$OUT/can/bus.candump" "$OUT/lcm/bus.candump" > "$LOG" 2>&1 ||
	fail_in "the candump logs of the vcan0 and the LCM session differ (above)"
record same-candump "$LOG"

# ---- malformed: frames injected with cansend during a session are rejected and counted
LOG=$OUT/malformed.log st=PASS
cat "$OUT/inject.out" "$OUT/inject.sent" "$OUT/inject/firmware.log" > "$LOG" 2> /dev/null
[ "$(grep -c injected "$OUT/inject.sent" 2> /dev/null)" = 2 ] || fail_in "the two frames were not injected (no SYNC seen on vcan0?)"
fl=$(grep -E 'crc errors [0-9]+' "$OUT/inject/firmware.log" 2> /dev/null | tail -n 1)
echo "firmware: $fl" >> "$LOG"
[[ $fl =~ crc\ errors\ ([0-9]+) ]] && [ "${BASH_REMATCH[1]}" -ge 1 ] || fail_in "the bad-CRC frame was not counted as a CRC error"
[[ $fl =~ malformed\ ([0-9]+) ]] && [ "${BASH_REMATCH[1]}" -ge 1 ] || fail_in "the unknown-id frame was not counted as malformed"
[ "$(field "$OUT/inject/report.json" "r['telemetry']['crc_errors']")" -ge 1 ] 2> /dev/null || fail_in "report telemetry crc_errors < 1"
# the design: a corrupt frame is dropped and counted; one is not a fault, the session goes on
[ "$(field "$OUT/inject/report.json" "r['summary']['repetitions_complete']")" = 1 ] || fail_in "the session did not complete its repetition"
[ "$(field "$OUT/inject/report.json" "r['repetitions'][0]['faults']")" = "[]" ] || fail_in "a fault latched: $(field "$OUT/inject/report.json" "r['repetitions'][0]['faults']")"
record malformed "$LOG"

{
	echo '<?xml version="1.0" encoding="UTF-8"?>'
	echo "<testsuite name=\"hil-vcan\" tests=\"${#CASES[@]}\" failures=\"$failed\">"
	printf '%s\n' "${CASES[@]}"
	echo "</testsuite>"
} > "$BUILD/junit/hil-vcan.xml"
echo "hil-vcan: ${#CASES[@]} cases, $failed failed"
exit $((failed > 0))
