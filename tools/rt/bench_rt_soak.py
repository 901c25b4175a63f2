#!/usr/bin/env python3
"""make bench-rt-soak: the real-time soak of issue 18 (docs/realtime.md).

For each variant (`hog`: a busy-loop process pinned to every CPU but the session's; `nohog`):
  1. rt-cyclic: the machine's own wake-up latency for --baseline-s seconds on the session's CPU,
     set up as the session's processes are (memory locked, SCHED_FIFO, pinned);
  2. the session hil/scenarios/bench/rt-soak.toml (~66 s at 1 kHz over the LCM tunnel, firmware and
     plant SCHED_FIFO at timing.rt_priority, both pinned to the session's CPU);
and prints, per variant: load average, the CPU time the hypervisor took from this VM (steal,
/proc/stat), what was granted, deadline misses, wake-up latency p50/p99/max of the firmware and
the plant, stale samples, faults and the verdict.  Writes DIR/summary.json and DIR/summary.md.

usage: tools/rt/bench_rt_soak.py [--build B] [--out DIR] [--only hog|nohog] [--cpu N]
                                 [--baseline-s S] [--scenario FILE]
Exit 0 when every session ran (whatever its figures: they are measurements), 1 otherwise.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, ROOT)

SCENARIO = os.path.join(ROOT, "hil", "scenarios", "bench", "rt-soak.toml")
VARIANTS = ("hog", "nohog", "hog-other")


def cpu_times() -> dict[str, list[int]]:
    """/proc/stat per CPU: user nice system idle iowait irq softirq steal (jiffies)."""
    out = {}
    with open("/proc/stat", encoding="ascii") as fh:
        for ln in fh:
            if ln.startswith("cpu"):
                f = ln.split()
                out[f[0]] = [int(x) for x in f[1:9]]
    return out


def steal_pct(a: dict, b: dict, cpu: str) -> float | None:
    if cpu not in a or cpu not in b:
        return None
    d = [y - x for x, y in zip(a[cpu], b[cpu])]
    tot = sum(d)
    return 100.0 * d[7] / tot if tot > 0 else None  # steal: time the hypervisor ran something else


def loadavg() -> str:
    with open("/proc/loadavg", encoding="ascii") as fh:
        return " ".join(fh.read().split()[:3])


def start_hogs(cpus: list[int]) -> list[subprocess.Popen]:
    """One busy loop per CPU in cpus (SCHED_OTHER, pinned)."""
    hogs = []
    for c in cpus:
        hogs.append(subprocess.Popen([sys.executable, "-c", "while True: pass"],
                                     preexec_fn=lambda c=c: os.sched_setaffinity(0, {c})))
    return hogs


def stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        p.kill()
    for p in procs:
        p.wait()


def cyclic(build: str, seconds: int, prio: int, cpu: int) -> dict:
    exe = os.path.join(ROOT, build, "bin", "rt-cyclic")
    r = subprocess.run([exe, str(seconds), str(prio), str(cpu)], capture_output=True, text=True,
                       timeout=seconds + 60)
    m = re.search(r"wake-up latency: n=(\d+) p50_us=(-?\d+) p99_us=(-?\d+) max_us=(-?\d+) late=(\d+)", r.stdout)
    g = re.search(r"granted (.*)", r.stdout)
    if r.returncode != 0 or m is None:
        return {"error": (r.stdout + r.stderr)[-500:]}
    n, p50, p99, mx, late = (int(x) for x in m.groups())
    return {"n": n, "p50_us": p50, "p99_us": p99, "max_us": mx, "late": late, "granted": g.group(1) if g else None}


def session(build: str, scenario: str, cpu: int, out: str, prio: int | None = None) -> tuple[int, dict | None, str]:
    import tomllib

    import tomli_w
    with open(scenario, "rb") as fh:
        raw = tomllib.load(fh)
    raw.setdefault("timing", {})["cpu"] = str(cpu)
    if prio is not None:
        raw["timing"]["rt_priority"] = prio
    os.makedirs(out, exist_ok=True)
    scen = os.path.join(out, "rt-soak.toml")
    with open(scen, "wb") as fh:
        fh.write(tomli_w.dumps(raw).encode())
    sess = os.path.join(out, "session")
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), scen, "--out", sess, "--build", build, "--no-build",
                        "--force"], capture_output=True, text=True,
                       env=dict(os.environ, HIL_PYTHON=sys.executable))
    doc = None
    if os.path.isfile(os.path.join(sess, "report.json")):
        with open(os.path.join(sess, "report.json"), encoding="utf-8") as fh:
            doc = json.load(fh)
    return r.returncode, doc, r.stdout + r.stderr


def figures(doc: dict) -> dict:
    rt = doc.get("realtime") or {}
    pr = rt.get("processes", {})

    def lat(role):
        return (pr.get(role) or {}).get("latency_us") or {}

    def granted(role):
        g = (pr.get(role) or {}).get("granted") or {}
        return f"{g.get('policy')} {g.get('priority') or ''}".strip() + (", mlock" if g.get("mlock") else "") + \
            (f", CPU {g['cpu']}" if g.get("cpu") is not None else "")
    faults = sorted({f for r in doc["repetitions"] for f in r["faults"]})
    return {"wall_s": doc["wall_time_s"], "sim_s": doc["sim_time_s"], "ticks": doc["telemetry"]["ticks"],
            "deadline_misses": rt.get("deadline_misses"), "deadline_misses_log": rt.get("deadline_misses_log"),
            "fw": lat("firmware"), "plant": lat("plant"), "fw_granted": granted("firmware"),
            "plant_granted": granted("plant"),
            "not_granted": {k: v.get("not_granted") for k, v in pr.items() if v.get("not_granted")},
            "stale_frames": doc["telemetry"]["stale_frames"], "faults": faults,
            "repetitions_complete": doc["summary"].get("repetitions_complete", 0), "passed": doc["passed"],
            "failure": (doc.get("failure") or {}).get("reason")}


def fmt(v) -> str:
    return "—" if v is None else (f"{v:.0f}" if isinstance(v, float) else str(v))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "sessions",
                                                  f"rt-soak-{datetime.datetime.now(datetime.timezone.utc):%Y%m%d-%H%M%S}"))
    ap.add_argument("--only", choices=VARIANTS, help="one variant (hog-other: with the hog, without SCHED_FIFO)")
    ap.add_argument("--cpu", type=int, help="the session's CPU (default: the last this process may use)")
    ap.add_argument("--baseline-s", type=int, default=10)
    ap.add_argument("--scenario", default=SCENARIO)
    ap.add_argument("--drop-logs", action="store_true", help="delete the sessions' logs once summarised")
    a = ap.parse_args()
    allowed = sorted(os.sched_getaffinity(0))
    cpu = allowed[-1] if a.cpu is None else a.cpu
    if cpu not in allowed:
        print(f"bench-rt-soak: --cpu {cpu}: not one of this process's CPUs {allowed}", file=sys.stderr)
        return 2
    others = [c for c in allowed if c != cpu]
    import tomllib
    with open(a.scenario, "rb") as fh:
        prio = int(tomllib.load(fh).get("timing", {}).get("rt_priority", 80))
    chk = subprocess.run(["chrt", "-f", str(prio), "true"], capture_output=True, text=True)
    fifo_ok = chk.returncode == 0
    print(f"bench-rt-soak: session on CPU {cpu}, hog on {others or 'no other CPU'}; `chrt -f {prio} true`: "
          f"{'SCHED_FIFO allowed' if fifo_ok else 'refused: ' + chk.stderr.strip()}; out {a.out}", flush=True)
    rows = []
    for variant in (["hog", "nohog"] if a.only is None else [a.only]):
        hogs = start_hogs(others) if variant.startswith("hog") else []
        vprio = 0 if variant == "hog-other" else prio
        try:
            time.sleep(1.0 if hogs else 0.0)
            row = {"variant": variant, "hog_cpus": others if hogs else [], "load_before": loadavg()}
            if a.baseline_s > 0:
                t0 = cpu_times()
                row["cyclic"] = cyclic(a.build, a.baseline_s, vprio, cpu)
                row["cyclic"]["steal_pct"] = steal_pct(t0, cpu_times(), f"cpu{cpu}")
            t0 = cpu_times()
            rc, doc, text = session(a.build, a.scenario, cpu, os.path.join(a.out, variant), vprio)
            t1 = cpu_times()
            row.update({"exit": rc, "load_after": loadavg(), "steal_pct": steal_pct(t0, t1, f"cpu{cpu}"),
                        "steal_pct_all": steal_pct(t0, t1, "cpu")})
            if doc is not None:
                row.update(figures(doc))
                sess = os.path.join(a.out, variant, "session")
                st = (doc.get("realtime") or {}).get("stalls") or {}
                row["stalls"] = {"events": st.get("events"), "late_ticks": st.get("late_ticks"),
                                 "stalled_s": st.get("total_s"), "longest_ms": st.get("longest_ms")}
                if a.drop_logs:  # ~1.3 kB per tick: a soak writes ~130 MB
                    for f in ("telemetry.lcmlog", "truth.lcmlog", "bus.candump"):
                        if os.path.exists(os.path.join(sess, f)):
                            os.remove(os.path.join(sess, f))
            else:
                row["error"] = text[-1500:]
        finally:
            stop(hogs)
        rows.append(row)
        c = row.get("cyclic", {})
        print(f"  {variant}: load {row['load_before']} -> {row['load_after']}, steal {fmt(row['steal_pct'])} % of CPU {cpu}"
              f" | rt-cyclic p50/p99/max {fmt(c.get('p50_us'))}/{fmt(c.get('p99_us'))}/{fmt(c.get('max_us'))} us,"
              f" late {fmt(c.get('late'))}/{fmt(c.get('n'))}", flush=True)
        if "error" in row:
            print(f"  {variant}: no report: {row['error']}", flush=True)
            continue
        print(f"  {variant}: {row['ticks']} ticks in {row['wall_s']:.1f} s; deadline misses {row['deadline_misses']} "
              f"(log {row['deadline_misses_log']}); firmware p50/p99/max {fmt(row['fw'].get('p50_us'))}/"
              f"{fmt(row['fw'].get('p99_us'))}/{fmt(row['fw'].get('max_us'))} us; plant "
              f"{fmt(row['plant'].get('p50_us'))}/{fmt(row['plant'].get('p99_us'))}/{fmt(row['plant'].get('max_us'))} us;"
              f" stalls >= 1 ms: {row['stalls']['events']} ({row['stalls']['stalled_s']:.2f} s in all, longest"
              f" {row['stalls']['longest_ms']:.0f} ms); stale {row['stale_frames']}; faults {row['faults'] or 'none'}; repetitions {row['repetitions_complete']};"
              f" {'PASSED' if row['passed'] else 'FAILED'}; granted firmware {row['fw_granted']}, plant {row['plant_granted']}"
              + (f"; not granted {row['not_granted']}" if row["not_granted"] else ""), flush=True)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump({"cpu": cpu, "fifo_allowed": fifo_ok, "priority": prio, "rows": rows}, fh, indent=2)
    md = ["| variant | load (1/5/15 min) before → after | steal [% of CPU] | rt-cyclic p50/p99/max [µs] | ticks | misses (log) | stalls ≥ 1 ms: n, total [s], longest [ms] | firmware p50/p99/max [µs] | plant p50/p99/max [µs] | stale | faults | verdict |",
          "|---|---|---:|---|---:|---:|---|---|---|---:|---|---|"]
    for r in rows:
        c = r.get("cyclic", {})
        if "error" in r:
            md.append(f"| {r['variant']} | {r['load_before']} | {fmt(r.get('steal_pct'))} | — | — | — | — | — | — | — | — | no report |")
            continue
        md.append(f"| {r['variant']} | {r['load_before']} → {r['load_after']} | {fmt(r['steal_pct'])} | "
                  f"{fmt(c.get('p50_us'))}/{fmt(c.get('p99_us'))}/{fmt(c.get('max_us'))} | {r['ticks']} | "
                  f"{r['deadline_misses']} ({r['deadline_misses_log']}) | {r['stalls']['events']}, "
                  f"{r['stalls']['stalled_s']:.2f}, {r['stalls']['longest_ms']:.0f} | {fmt(r['fw'].get('p50_us'))}/{fmt(r['fw'].get('p99_us'))}/"
                  f"{fmt(r['fw'].get('max_us'))} | {fmt(r['plant'].get('p50_us'))}/{fmt(r['plant'].get('p99_us'))}/"
                  f"{fmt(r['plant'].get('max_us'))} | {r['stale_frames']} | {', '.join(map(str, r['faults'])) or '—'} | "
                  f"{'passed' if r['passed'] else 'failed'} |")
    with open(os.path.join(a.out, "summary.md"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(md) + "\n")
    print("\n".join(md))
    return 0 if all("error" not in r for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
