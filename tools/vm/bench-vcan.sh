#!/bin/bash
# tools/vm/bench-vcan.sh BUILD TOOL (make bench-vcan): figures for docs/vcan.md, not a test.
#   - the path run-on-vcan takes here
#   - vm path: wall time of `run-on-vcan true` (boot + run + power-off) over RUNS runs, and the
#     guest's uptime when the job starts (kernel + initramfs + mounts) and ends
#   - CAN_RAW ping-pong round trip (median, p99, max) over ROUNDS rounds on vcan0, wherever
#     run-on-vcan runs it
# RUNS (default 5) and ROUNDS (default 10000) can be set in the environment.
set -u
BUILD=$1 TOOL=$2
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
RUN=$HERE/../vcan/run-on-vcan
RUNS=${RUNS:-5} ROUNDS=${ROUNDS:-10000}
export BUILD
echo "bench-vcan: host $(uname -r), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
if python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)' 2> /dev/null &&
	[ "${VCAN_MODE:-auto}" != vm ]; then
	path=native
else
	path=vm
fi
echo "bench-vcan: path $path"
if [ $path = vm ]; then
	tools=$(mktemp)
	"$HERE/build-vm" "${VM_DIR:-$BUILD/vm}" >&2
	for ((i = 1; i <= RUNS; i++)); do
		VM_VERBOSE=1 "$RUN" true 2>&1 | grep '^run-in-vm: wall' | tee -a "$tools"
	done
	python3 - "$tools" << 'PY'
import re, statistics, sys
w, b, j, p = [], [], [], []
for line in open(sys.argv[1]):
    m = re.search(r"wall ([\d.]+) s = boot ([\d.]+) s .* job ([\d.]+) s \+ power-off ([\d.]+) s", line)
    if m:
        w.append(float(m[1])); b.append(float(m[2])); j.append(float(m[3])); p.append(float(m[4]))
if not w:
    sys.exit("bench-vcan: no timing lines")
med = statistics.median
print(f"bench-vcan: run-on-vcan true ({len(w)} runs): wall median {med(w):.2f} s (min {min(w):.2f}, max {max(w):.2f}); "
      f"boot median {med(b):.2f} s, job (bash + exec true) {med(j):.2f} s, power-off {med(p):.2f} s")
PY
	rm -f "$tools"
fi
t0=$(date +%s.%N)
"$RUN" "$TOOL" pingpong vcan0 "$ROUNDS" 2>&1 | grep -v '^run-on-vcan: SocketCAN path'
echo "bench-vcan: ping-pong run wall $(awk -v a="$(date +%s.%N)" -v b="$t0" 'BEGIN { printf "%.1f", a - b }') s ($path)"
