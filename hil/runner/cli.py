"""hil/run: run one HIL session from a scenario file and write its folder.

usage: hil/run SCENARIO.toml [--out DIR] [--build BUILD] [--no-build] [--force] [--quiet]
       hil/run --check SCENARIO.toml ...     validate scenario files only
       hil/run --analyze DIR                 recompute report and plots of a session folder
       hil/run --export csv|parquet|npz DIR  write the session folder's table (docs/export.md)

Exit status (EXIT_CODES, also in --help): 0 the session passed its checks; 1 it failed (the
reason is printed and in report.json); 2 usage error, bad scenario file or a folder that
--analyze/--export cannot read; 3 the build or the session set-up failed; 130 interrupted.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

from . import analyze, inputs, lcmlog, lcmtype, metrics, params, procs, realtime, report, scenario, telemetry
from .params import ROOT
from .supervise import Proc, Supervisor
from .trace import PHASE_NAMES, PHASE_TRACK

DBC_PATH = os.path.join(ROOT, "hil", "bus", "scara.dbc")
SESSION_FILES = ("report.json", "report.md", "report.html", "junit.xml", "force_first_last.png",
                 "force_error.png", "velocity.png", "rms_vs_repetition.png", "path.png", "ilc_table.png",
                 "session.csv", "session.parquet", "session.npz", procs.F_SCENARIO, procs.F_PARAMS, procs.F_ILC,
                 procs.F_TELEMETRY, procs.F_TRUTH, procs.F_CANDUMP, procs.F_WORKPIECE,
                 "plant.log", "firmware.log", "sil.log", "build.log", "scenario.json")


def frame_senders(path: str = DBC_PATH) -> dict[str, str] | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            text = fh.read()
    except FileNotFoundError:
        return None
    import re
    return dict(re.findall(r"^BO_\s+\d+\s+([A-Za-z_]\w*)\s*:\s*\d+\s+(\w+)", text, flags=re.M))


def load_scenario(path: str, transport: str | None = None) -> scenario.Scenario:
    """A scenario file, validated against the DBC and the firmware's parameter table;
    transport overrides its `transport` key (validated by the same rule)."""
    if transport is None:
        return scenario.load(path, frames=scenario.dbc_frame_names(DBC_PATH), param_table=params.load_table())
    try:
        with open(path, "rb") as fh:
            raw = scenario.tomllib.loads(fh.read().decode("utf-8"))
    except (OSError, UnicodeDecodeError, scenario.tomllib.TOMLDecodeError):
        return load_scenario(path)  # the normal path reports the error
    raw["transport"] = transport
    import tomli_w
    return scenario.parse(tomli_w.dumps(raw), path, frames=scenario.dbc_frame_names(DBC_PATH),
                          param_table=params.load_table())


def git_commit() -> str | None:
    try:
        r = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty", "--abbrev=12"],
                           capture_output=True, text=True, timeout=10)
        return r.stdout.strip() or None
    except (OSError, subprocess.TimeoutExpired):
        return None


class Progress:
    """Prints one line per finished repetition from the live telemetry; injects process faults."""

    def __init__(self, sc, follower: telemetry.Follower | None, quiet: bool, out=sys.stdout):
        self.sc = sc
        self.f = follower
        self.quiet = quiet
        self.out = out
        self.rep = 0
        self.buf: dict[str, list] = {c: [] for c in ("fn", "fn_ref", "vt", "vt_ref")}
        self.t_wall0 = time.monotonic()
        self.pending = [f for f in sc.faults if f["kind"] in scenario.PROCESS_FAULTS]
        self.sim_s = 0.0
        self.phase = None

    def say(self, msg: str) -> None:
        if not self.quiet:
            print(msg, file=self.out, flush=True)

    def _finish_rep(self) -> None:
        if self.rep <= 0:
            return
        n = self.sc.task["repetitions"]
        if self.buf["fn"]:
            m = metrics.repetition_metrics(np.array(self.buf["fn"]), np.array(self.buf["fn_ref"]),
                                           np.array(self.buf["vt"]), np.array(self.buf["vt_ref"]))
            self.say(f"  rep {self.rep:>2}/{n}: tracked {m['track_time_s']:6.2f} s  rms fn {m['rms_fn']:.3f} N "
                     f"(LP {m['rms_fn_lp']:.3f}, HP {m['rms_fn_hp']:.3f})  rms vt {m['rms_vt'] * 1000:.2f} mm/s  "
                     f"peak {m['peak_fn']:.1f} N   [sim {self.sim_s:.1f} s, wall {time.monotonic() - self.t_wall0:.1f} s]")
        else:
            self.say(f"  rep {self.rep:>2}/{n}: no tracking phase   [sim {self.sim_s:.1f} s]")
        for v in self.buf.values():
            v.clear()

    def __call__(self, sup: Supervisor) -> None:
        self.follow(sup)
        self.inject(sup)

    def follow(self, sup: Supervisor | None) -> None:
        if self.f is not None:
            try:
                cols = self.f.poll()
            except lcmlog.LogError as e:
                if sup is not None:
                    sup._fail("runner", f"cannot follow the telemetry log: {e}")
                return
            if cols is not None:
                self.sim_s = self.f.ticks / 1000.0
                reps = cols["rep"].astype(int)
                track = cols["phase"].astype(int) == PHASE_TRACK
                for r in np.unique(reps):
                    if r != self.rep:
                        self._finish_rep()
                        self.rep = int(r)
                    m = (reps == r) & track
                    for c in self.buf:
                        self.buf[c].extend(cols[c][m].tolist())

    def inject(self, sup: Supervisor) -> None:
        for f in list(self.pending):
            if self.sim_s >= f["at_s"]:
                self.pending.remove(f)
                what = f"{f['kind']} at simulated t = {f['at_s']:g} s"
                target = "plant" if f["kind"].endswith("plant") else "firmware"
                sig = signal.SIGKILL if f["kind"].startswith("kill") else signal.SIGSTOP
                self.say(f"  fault: {what}")
                sup.inject(target, sig, what)

    def done(self) -> None:
        self._finish_rep()


def session_file(name: str) -> bool:
    """A file a session writes (a refused ILC table is kept as ilc_table.bin.rejected.N)."""
    return name in SESSION_FILES or re.fullmatch(re.escape(procs.F_ILC) + r"\.rejected\.\d+", name) is not None


ILC_REFUSED = re.compile(r"^scara-fc: (ILC table .* refused: .*)$", re.M)


CANDUMP_BASE = re.compile(r"^scara-fc: candump .*: time base (\d+) us since the epoch", re.M)


def pil_stats(out: str) -> dict | None:
    """Processor-in-the-loop (controller.target = "pil", docs/pil.md): the target's instruction
    counts per tick and the speed, as scara-fc --pil-stats wrote them (pil.json), or None."""
    p = os.path.join(out, procs.F_PIL)
    try:
        with open(p, encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def candump_time_base(out: str) -> int | None:
    """The lockstep candump's time base the firmware printed (docs/bus.md "Logs"), or None."""
    for name in ("firmware.log", "sil.log"):
        try:
            with open(os.path.join(out, name), encoding="utf-8", errors="replace") as f:
                m = CANDUMP_BASE.search(f.read())
        except OSError:
            continue
        if m:
            return int(m.group(1))
    return None


def ilc_table_status(sc, out: str) -> dict:
    """The requested starting ILC table and the firmware's refusal of it, from its log (the
    firmware moves a refused table aside and learns from zero: the session must say so)."""
    refused = []
    for role in ("firmware", "sil"):
        try:
            with open(os.path.join(out, f"{role}.log"), encoding="utf-8", errors="replace") as fh:
                refused += ILC_REFUSED.findall(fh.read())
        except OSError:
            pass
    kept = sorted(f for f in os.listdir(out) if session_file(f) and f not in SESSION_FILES) if os.path.isdir(out) else []
    return {"requested": sc.ilc.get("table"), "refused": [r.replace(out + os.sep, "") for r in refused],
            "kept_as": kept}


def prepare(sc, out: str, force: bool) -> None:
    if os.path.exists(out) and not os.path.isdir(out):
        raise SetupError(f"--out {out}: exists and is not a folder")
    if os.path.isdir(out) and os.listdir(out):
        known = [f for f in os.listdir(out) if session_file(f)]
        other = [f for f in os.listdir(out) if not session_file(f)]
        if not force or other:
            raise SetupError(f"--out {out}: folder is not empty ({', '.join(sorted(os.listdir(out))[:5])}"
                             f"{' ...' if len(os.listdir(out)) > 5 else ''}); "
                             + ("choose an empty or new folder" if other else "pass --force to replace the session in it"))
        for f in known:
            os.remove(os.path.join(out, f))
    os.makedirs(out, exist_ok=True)


class SetupError(RuntimeError):
    pass


# hil/run's exit status (main() returns these; --help lists them)
EXIT_CODES = {0: "the session passed its checks (--check: the files are valid; --analyze: the report passes)",
              1: "the session failed a check or a process failed (the reason is printed and in report.json)",
              2: "usage error, bad scenario or input file, a process refused its input at start-up, or a "
                 "folder --analyze/--export cannot read (the previous report is kept)",
              3: "the build or the session set-up failed (make, binaries, ports)",
              130: "interrupted (Ctrl-C)"}


def build(targets: list[str], build_dir: str, log: str, quiet: bool) -> None:
    if not targets:
        return
    cmd = ["make", "-C", ROOT, "--no-print-directory", "-j2", f"BUILD={build_dir}"] + targets
    if not quiet:
        print(f"build: make {' '.join(cmd[3:])}", flush=True)
    with open(log, "wb") as fh:
        r = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        with open(log, encoding="utf-8", errors="replace") as fh:
            lines = fh.read().splitlines()[-15:]
        raise SetupError(f"build failed (make exit {r.returncode}); last lines of {log}:\n  " + "\n  ".join(lines))


class AnalyzeError(RuntimeError):
    """--analyze cannot recompute the report from the folder's files (hil/run exit 2; the
    previous report is left as it was)."""


def _leftover(path: str) -> int:
    """Bytes after the last complete event of an LCM log."""
    with open(path, "rb") as fh:
        buf = fh.read()
    return len(buf) - lcmlog.parse(buf, path)[1]


def _check_recorded(out: str, logs: list[str], truncated: list[str], ticks: int, recorded: dict) -> None:
    """--analyze: the logs must be the ones the session wrote: none cut shorter than the session
    left them (its report.json's telemetry.ticks and telemetry.log_bytes), no last event cut
    short that the session did not already record (a process killed mid-write)."""
    rt = recorded.get("telemetry") if isinstance(recorded.get("telemetry"), dict) else {}
    was_cut = set(rt.get("truncated_logs") or [])
    for name in truncated:
        if name not in was_cut:
            p = os.path.join(out, name)
            raise AnalyzeError(f"{p}: truncated: its last event is cut short ({_leftover(p)} bytes after the "
                               f"last complete event, {os.path.getsize(p)} bytes in all)")
    sizes = rt.get("log_bytes") if isinstance(rt.get("log_bytes"), dict) else {}
    for p in logs:
        want, got = sizes.get(os.path.basename(p)), os.path.getsize(p)
        if isinstance(want, int) and got < want:
            raise AnalyzeError(f"{p}: truncated: {got} bytes, the session wrote {want} (report.json "
                               f"telemetry.log_bytes); {ticks} ticks read"
                               + (f", {rt['ticks']} recorded" if isinstance(rt.get("ticks"), int) else ""))
    if isinstance(rt.get("ticks"), int) and ticks < rt["ticks"]:
        p = os.path.join(out, procs.F_TELEMETRY)
        raise AnalyzeError(f"{p}: truncated: {ticks} ticks ({os.path.getsize(p)} bytes), the session "
                           f"recorded {rt['ticks']} ticks (report.json telemetry.ticks)")


def analyse_folder(sc, out: str, failure, procs_report: dict, wall_s: float, quiet: bool,
                   recorded: dict | None = None) -> dict:
    """Read the logs of a session folder, write report.json/report.md/junit.xml/plots.
    recorded (--analyze): the folder's previous report.json ({} when there is none); then an
    unreadable, missing or cut log raises AnalyzeError before anything is written."""
    tel = os.path.join(out, procs.F_TELEMETRY)
    truth = os.path.join(out, procs.F_TRUTH)
    logs = [p for p in (tel, truth) if os.path.isfile(p)]
    tr = None
    truncated: list[str] = []
    try:
        if os.path.isfile(tel):
            # a process killed mid-write leaves its last event cut short: drop it, say so
            tr = telemetry.read_trace(logs, truncated=truncated)
    except lcmlog.LogError as e:
        if recorded is not None:
            raise AnalyzeError(f"cannot read the telemetry: {e}") from None
        if failure is None:
            failure = {"process": "runner", "reason": f"cannot read the telemetry: {e}"}
    if recorded is not None:
        if tr is None:
            raise AnalyzeError(f"{tel}: no such file (the folder has no telemetry to analyze)")
        _check_recorded(out, logs, truncated, len(tr), recorded)
    elif truncated and failure is None:
        # every process exited normally, yet a log ends mid-event: the session's figures would
        # rest on a cut log
        failure = {"process": "runner", "reason": "; ".join(
            f"{f}: truncated: its last event is cut short ({_leftover(os.path.join(out, f))} bytes) although "
            "every process exited normally" for f in truncated)}
    n = sc.task["repetitions"]
    if tr is None:
        from .trace import COLUMNS, Trace
        tr = Trace({c: np.array([]) for c in COLUMNS})
        if failure is None:
            failure = {"process": "runner", "reason": f"no telemetry log ({tel})"}
    rows = analyze.repetition_rows(tr, expected=n)
    tot = analyze.totals(tr)
    try:
        tot["content_hash"] = telemetry.content_hash(logs)
    except (lcmlog.LogError, lcmtype.LcmTypeError):
        tot["content_hash"] = None
    tot["truncated_logs"] = truncated
    tot["log_bytes"] = {os.path.basename(p): os.path.getsize(p) for p in logs}
    tot["ilc_table"] = ilc_table_status(sc, out)
    tot["realtime"] = realtime.summary(sc, out, tr, tot["deadline_misses"])
    tot["pil"] = pil_stats(out)
    tot["candump_time_base_us"] = candump_time_base(out)
    chk = analyze.checks(rows, sc.limits, failure, tot, n)
    files = {"scenario": procs.F_SCENARIO, "telemetry_log": procs.F_TELEMETRY}
    for k, f in (("truth_log", procs.F_TRUTH), ("candump", procs.F_CANDUMP), ("params", procs.F_PARAMS),
                 ("ilc_table", procs.F_ILC)):
        if os.path.isfile(os.path.join(out, f)):
            files[k] = f
    if not os.path.isfile(tel):
        del files["telemetry_log"]
    files.update(plots_safe(tr, rows, sc, out))
    files.update({"report_json": "report.json", "report_md": "report.md", "report_html": "report.html",
                  "junit": "junit.xml"})
    doc = report.build(scenario=sc, rows=rows, summary=analyze.summary(rows), checks=chk, failure=failure,
                       totals=tot, sim_time_s=tr.sim_time_s(), wall_time_s=wall_s, processes=procs_report,
                       files=files, git_commit=git_commit())
    # all three to temporary files first, renamed only once every one is written: a failure
    # half-way leaves the previous report whole
    names = ("report.json", "report.md", "report.html", "junit.xml")
    tmps = [os.path.join(out, f".{f}.tmp") for f in names]
    try:
        report.write_json(doc, tmps[0])
        with open(tmps[1], "w", encoding="utf-8") as fh:
            fh.write(report.markdown(doc))
        with open(tmps[2], "w", encoding="utf-8") as fh:
            fh.write(report.html(doc))
        with open(tmps[3], "wb") as fh:
            fh.write(report.junit(doc))
        for t, f in zip(tmps, names):
            os.replace(t, os.path.join(out, f))
    finally:
        for t in tmps:
            if os.path.exists(t):
                os.remove(t)
    return doc


def plots_safe(tr, rows, sc, out) -> dict:
    if os.environ.get("SCARA_HIL_NO_PLOTS") == "1":
        return {}  # campaigns that read only the figures (make bench-faults: 95 % of a row's time)
    from . import plots
    table = params.load_table() or {}
    q2 = []
    for k, dflt in (("q2_min", 10.0), ("q2_max", 165.0)):
        v = sc.controller["params"].get(k)
        q2.append(float(v) if v is not None else (table[k].default if k in table else dflt))
    return plots.all_plots(tr, rows, sc.workpiece, out, sc.name, (q2[0], q2[1]))


def gain_check(sc, out: str, say) -> None:
    """The book's Chapter 5 gain conditions for a Ch.5 mode (scenario `controller.gain_check`):
    tools/gaincheck.py --from-scenario on the scenario file, its output kept in gaincheck.txt.
    A violation refuses the scenario (exit 2, naming the condition) with `refuse`, printed with `warn`."""
    from .scenario import CH5_MODES
    how = sc.controller.get("gain_check", "warn")
    if how == "off" or sc.controller["mode"] not in CH5_MODES:
        return
    tool = os.path.join(params.ROOT, "tools", "gaincheck.py")
    r = subprocess.run([sys.executable, tool, "--from-scenario", sc.path], capture_output=True,
                       text=True, cwd=params.ROOT)
    with open(os.path.join(out, "gaincheck.txt"), "w", encoding="utf-8") as fh:
        fh.write(r.stdout + r.stderr)
    if r.returncode == 0:
        say(f"  gain conditions of mode {sc.controller['mode']} hold (gaincheck.txt)")
        return
    why = [ln for ln in r.stderr.splitlines() if ln.strip()] or ["gaincheck.py exit %d" % r.returncode]
    if r.returncode != 1:  # the tool could not check (bad set, model): always an error
        raise SetupError(f"{sc.path}: controller.gain_check: the gain check could not run: {why[-1]}")
    if how == "refuse":
        raise scenario.ScenarioError(f"{sc.path}: `controller.gain_check` = 'refuse': {'; '.join(why)} "
                         "(set controller.gain_check = 'warn' to run anyway)")
    for ln in why:
        print(f"  warning: {ln}", file=sys.stderr, flush=True)


def check_inputs(scs, build_dir: str, no_build: bool, quiet: bool, log: str | None = None) -> None:
    """The plant's and the firmware's own checks of each scenario's input files (inputs.py),
    building the checking programs first unless no_build.  ScenarioError on a refusal."""
    targets = sorted({t for sc in scs for _, t in inputs.tools(sc, build_dir) if t})
    if not no_build and targets:
        if log is None:
            with tempfile.NamedTemporaryFile(prefix="hil-check-build-", suffix=".log", delete=False) as fh:
                log = fh.name
            try:
                build(targets, build_dir, log, True)
            finally:
                os.unlink(log)
        else:
            build(targets, build_dir, log, quiet)
    for sc in scs:
        try:
            inputs.check(sc, build_dir)
        except inputs.ToolMissing as e:
            raise SetupError(f"cannot check {sc.path}: {e}") from None


def run_session(sc, out: str, build_dir: str, no_build: bool, force: bool, quiet: bool,
                live: str | None = None, live_every: int | None = None) -> dict:
    prepare(sc, out, force)
    say = (lambda m: None) if quiet else (lambda m: print(m, flush=True))
    gain_check(sc, out, say)
    roles = ["sil"] if sc.transport_kind == "loopback" else ["plant", "firmware"]
    cmds = {r: procs.command(r, build_dir) for r in roles}
    targets = sorted({t for _, t in cmds.values() if t} | {t for _, t in inputs.tools(sc, build_dir) if t} |
                     ({os.path.join(build_dir, procs.PIL_IMAGE)} if sc.controller.get("target") == "pil" else set()))
    if not no_build:
        build(targets, build_dir, os.path.join(out, "build.log"), quiet)
    # the plant's and the firmware's own checks of the input files, before any process starts:
    # a refused file is a bad input (exit 2), not a failed session
    check_inputs([sc], build_dir, True, quiet)
    for r, (argv, _) in cmds.items():
        if not (os.path.isfile(argv[0]) and os.access(argv[0], os.X_OK)) and shutil.which(argv[0]) is None:
            raise SetupError(f"{r} binary {argv[0]} does not exist" +
                             (" (run without --no-build, or `make`)" if no_build else ""))
    shutil.copyfile(sc.path, os.path.join(out, procs.F_SCENARIO))
    with open(os.path.join(out, "scenario.json"), "w", encoding="utf-8") as fh:
        json.dump(sc.to_dict(), fh, indent=2)
    params.write_param_file(os.path.join(out, procs.F_PARAMS), sc.firmware_params,
                            f"parameters of session {sc.name} (from {sc.path})")
    wpf = procs.workpiece_file(sc)
    if wpf:
        with open(os.path.join(out, procs.F_WORKPIECE), "w", encoding="utf-8") as fh:
            fh.write(wpf)
    if sc.ilc["table"]:
        shutil.copyfile(sc.ilc["table"], os.path.join(out, procs.F_ILC))
    try:
        sc.transport = procs.session_transport(sc)
        cpu = procs.session_cpu(sc)
    except RuntimeError as e:
        raise SetupError(str(e)) from None
    common = procs.common_args(sc)
    plist = []
    for r in roles:
        argv = list(cmds[r][0]) + common
        if r in ("plant", "sil"):
            argv += procs.plant_args(sc, out)
        if r in ("firmware", "sil"):
            argv += procs.firmware_args(sc, out, build_dir)
        argv += procs.fault_args(sc, frame_senders(), r)
        argv += procs.rt_args(sc, r)
        argv += procs.live_args(sc, r, live, live_every)
        progress_files = {"plant": [os.path.join(out, procs.F_TRUTH)],
                          "firmware": [os.path.join(out, procs.F_TELEMETRY)],
                          "sil": [os.path.join(out, procs.F_TELEMETRY), os.path.join(out, procs.F_TRUTH)]}[r]
        plist.append(Proc(r, argv, os.path.join(out, f"{r}.log"), progress_files))
    say(f"session {sc.name}: {sc.task['repetitions']} repetition(s), transport {sc.transport}, "
        f"timing {sc.timing['mode']}, seed {sc.seed}"
        + (f", both processes on CPU {cpu}" if cpu is not None else ""))
    say(f"  folder {out}")
    if live:
        say(f"  live view on {live} (channels {telemetry.TELEMETRY_CHANNEL}, {telemetry.TRUTH_CHANNEL}; "
            f"{' '.join(procs.live_args(sc, 'sil', live, live_every)[:2])}): make spy, or "
            f"python -m tools.liveview.liveplot --url '{live}'")
    prog = Progress(sc, telemetry.Follower(os.path.join(out, procs.F_TELEMETRY)), quiet)
    sup = Supervisor(plist, hang_timeout_s=sc.timing["hang_timeout_s"], max_wall_s=sc.timing["max_wall_s"],
                     on_poll=prog)
    t0 = time.monotonic()
    try:
        failure = sup.run()
    except RuntimeError as e:
        raise SetupError(str(e)) from None
    wall = time.monotonic() - t0
    prog.follow(None)  # the rest of the log, written after the last poll
    prog.done()
    if failure:
        say(f"session ended: FAILURE of {failure['process']}: {failure['reason']}")
    for msg in ilc_table_status(sc, out)["refused"]:
        print(f"hil/run: the requested starting ILC table was refused (the session learned from zero "
              f"and fails): {msg}", file=sys.stderr, flush=True)
    doc = analyse_folder(sc, out, failure, {p.name: p.to_report() for p in plist}, wall, quiet)
    return doc


def print_result(doc: dict, out: str) -> None:
    s = doc["summary"]
    for ln in report.truncated_lines(doc):
        print("  " + ln.replace("**", "").replace("`", ""))
    for c in doc["checks"]:
        if not c["passed"]:
            print(f"  check failed: {c['what']}: {c['value']} (limit {c['limit']})")
    if s.get("repetitions_complete"):
        print(f"  rms fn first/last {s['rms_fn_first']:.3f}/{s['rms_fn_last']:.3f} N "
              f"(ratio {s['rms_fn_ratio'] if s['rms_fn_ratio'] is not None else float('nan'):.3f}), "
              f"LP ratio {s['rms_fn_lp_ratio'] if s['rms_fn_lp_ratio'] is not None else float('nan'):.3f}")
    for ln in realtime.console(doc.get("realtime")):
        print(ln)
    spd = doc["speed"]
    print(f"  simulated {doc['sim_time_s']:.2f} s in {doc['wall_time_s']:.2f} s wall"
          + (f" ({spd:.1f}x real time)" if spd else ""))
    print(f"{'PASSED' if doc['passed'] else 'FAILED'}: report {os.path.join(out, 'report.md')} "
          f"(and report.html, report.json, plots, junit.xml in {out})")


def analyze_cmd(folder: str, quiet: bool) -> int:
    """hil/run --analyze: recompute the report of a session folder from its logs."""
    if not os.path.isdir(folder):
        raise AnalyzeError(("exists but is not a folder" if os.path.exists(folder) else "no such folder")
                           + "; expected a session folder written by hil/run (report.json, scenario.toml, "
                           "telemetry.lcmlog)")
    # the original file if it is still there (relative paths in it resolve from its folder),
    # else the session's copy.  scenario.json names it: a corrupt one is an error, not a reason
    # to guess; a folder without one (written before it existed) uses the copy, and says so.
    src = os.path.join(folder, procs.F_SCENARIO)
    sj = os.path.join(folder, "scenario.json")
    try:
        with open(sj, "rb") as fh:
            meta = json.loads(fh.read().decode("utf-8"))
    except FileNotFoundError:
        print(f"hil/run: note: {sj}: no such file; analyzing with the session's copy {src}", file=sys.stderr)
        meta = None
    except OSError as e:
        raise AnalyzeError(f"{sj}: cannot read it: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise AnalyzeError(f"{sj}: corrupt: not UTF-8 text (byte {e.start})") from None
    except ValueError as e:
        raise AnalyzeError(f"{sj}: corrupt: not JSON ({e})") from None
    if meta is not None:
        if not isinstance(meta, dict) or not isinstance(meta.get("path"), str) or not meta["path"]:
            got = type(meta).__name__ if not isinstance(meta, dict) else repr(meta.get("path"))
            raise AnalyzeError(f"{sj}: corrupt: expected an object whose 'path' is the scenario file, got {got}")
        if os.path.isfile(meta["path"]):
            src = meta["path"]
    if not os.path.isfile(src):
        raise AnalyzeError(f"{src}: no such file (the session's scenario)")
    sc = load_scenario(src)
    old: dict = {}
    rj = os.path.join(folder, "report.json")
    try:
        with open(rj, encoding="utf-8") as fh:
            old = json.load(fh)
        if not isinstance(old, dict):
            raise ValueError("not an object")
    except FileNotFoundError:
        old = {}
    except (OSError, ValueError) as e:
        print(f"hil/run: note: {rj}: unreadable ({e}); the session's failure, processes and wall time "
              "are lost, its logs cannot be checked against it", file=sys.stderr)
        old = {}
    if isinstance(old.get("transport"), str) and old["transport"]:
        # the transport the session ran on (`lcm` gets a free port at session start): re-reading
        # the scenario would give a new port, or the scenario's `lcm`, not the session's
        sc.transport = old["transport"]
    doc = analyse_folder(sc, folder, old.get("failure"), old.get("processes", {}), old.get("wall_time_s", 0.0),
                         quiet, recorded=old)
    print_result(doc, folder)
    return 0 if doc["passed"] else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hil/run", description="Run a scara-fc HIL session from a scenario "
                                 "file (docs/scenarios.md) and write its folder (docs/report.md).",
                                 epilog="exit status:\n" + "\n".join(
                                     textwrap.fill(v, 96, initial_indent=f"  {k:<4}", subsequent_indent=" " * 6)
                                     for k, v in EXIT_CODES.items()),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="*", help="scenario file (TOML)")
    ap.add_argument("--out", help="session folder (default: sessions/<name>-<UTC time>)")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"), help="make BUILD folder (default build)")
    ap.add_argument("--no-build", action="store_true", help="do not run make first")
    ap.add_argument("--force", action="store_true", help="replace a previous session in --out")
    ap.add_argument("--quiet", action="store_true", help="print only the result")
    ap.add_argument("--seed", type=int, help="override the scenario's seed (0 .. 2^31-1)")
    ap.add_argument("--transport", help="override the scenario's transport (same values as its `transport` key)")
    ap.add_argument("--check", action="store_true", help="validate the scenario file(s) and their input files "
                    "(by the plant's and the firmware's own checks) and exit")
    ap.add_argument("--analyze", metavar="DIR", help="recompute report and plots of a session folder")
    ap.add_argument("--export", nargs=2, metavar=("FORMAT", "DIR"),
                    help="write the session folder DIR's telemetry and ground truth as one table, DIR/session.FORMAT "
                    "(FORMAT csv, parquet or npz; docs/export.md) and exit")
    ap.add_argument("--live", nargs="?", const=procs.LIVE_URL, metavar="URL",
                    help="publish the telemetry and the ground truth on LCM while the session runs "
                    f"(default URL {procs.LIVE_URL}; docs/live-view.md)")
    ap.add_argument("--live-every", type=int, metavar="N", help="with --live: publish every N-th tick "
                    f"(default 1 in real time, {procs.LIVE_EVERY_LOCKSTEP} in lockstep)")
    ap.add_argument("--video", nargs="?", const="video.mp4", metavar="FILE",
                    help="after the session, render its ground truth in the MuJoCo scene to FILE in the "
                    "session folder (default video.mp4; .gif also; python -m tools.liveview.replay)")
    a = ap.parse_args(argv)
    try:
        if a.export:
            from . import export
            if a.scenario or a.analyze:
                print(f"hil/run: error: --export FORMAT DIR writes the table of an existing session folder; "
                      f"it takes no {'scenario file' if a.scenario else '--analyze'} (run the session first, "
                      "then export its --out folder)", file=sys.stderr)
                return 2
            try:
                print(export.export(a.export[1], a.export[0]))
                return 0
            except export.ExportError as e:
                print(f"hil/run: --export {a.export[0]} {a.export[1]}: {e}", file=sys.stderr)
                return 2
        if a.analyze:
            try:
                return analyze_cmd(a.analyze, a.quiet)
            except AnalyzeError as e:
                kept = os.path.isfile(os.path.join(a.analyze, "report.json"))
                print(f"hil/run: --analyze {a.analyze}: {e}" + ("; the previous report is kept" if kept else ""),
                      file=sys.stderr)
                return 2
        if not a.scenario:
            ap.print_usage(sys.stderr)
            print("hil/run: error: a scenario file is required", file=sys.stderr)
            return 2
        scs = [load_scenario(p, a.transport) for p in a.scenario]
        if a.check:
            check_inputs(scs, a.build, a.no_build, a.quiet)
            for sc in scs:
                print(f"{sc.path}: ok ({sc.name}: {sc.task['repetitions']} repetition(s), {sc.transport}, "
                      f"{sc.timing['mode']})")
            return 0
        if len(scs) != 1:
            print("hil/run: error: one scenario per session (use --check to validate several)", file=sys.stderr)
            return 2
        sc = scs[0]
        if a.live is not None and procs.check_live_url(a.live):
            print(f"hil/run: error: --live: {procs.check_live_url(a.live)}", file=sys.stderr)
            return 2
        if a.live_every is not None and not 1 <= a.live_every <= 1000000:
            print(f"hil/run: error: --live-every {a.live_every}: expected 1 .. 1000000", file=sys.stderr)
            return 2
        if a.seed is not None:
            if not 0 <= a.seed <= 2**31 - 1:
                print(f"hil/run: error: --seed {a.seed}: expected 0 .. {2**31 - 1}", file=sys.stderr)
                return 2
            sc.seed = a.seed
        out = a.out or os.path.join(ROOT, "sessions",
                                    f"{sc.name}-{datetime.datetime.now(datetime.timezone.utc):%Y%m%d-%H%M%S}")
        doc = run_session(sc, os.path.abspath(out), a.build, a.no_build, a.force, a.quiet,
                          live=a.live, live_every=a.live_every)
        print_result(doc, out)
        if a.video:
            from tools.liveview import replay  # the MuJoCo bindings are needed only here
            try:
                path = replay.render_session(out, os.path.join(out, a.video), build_dir=a.build)
            except replay.ReplayError as e:
                raise SetupError(f"--video: {e}") from None
            print(f"video: {path}")
        fail = doc.get("failure") or {}
        if fail.get("process") in doc["processes"] and doc["processes"][fail["process"]].get("exit") == 2:
            # the process that ended the session exited 2: by the process contract, a bad
            # command line or configuration, refused at start-up: a bad input, as the checks
            # before the session would have said had they known it
            print(f"hil/run: bad input: the {fail['process']} process refused its input at start-up (exit 2; "
                  f"{os.path.join(out, fail['process'] + '.log')})", file=sys.stderr)
            return 2
        return 0 if doc["passed"] else 1
    except scenario.ScenarioError as e:
        print(f"hil/run: bad scenario: {e}", file=sys.stderr)
        return 2
    except SetupError as e:
        print(f"hil/run: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("hil/run: interrupted", file=sys.stderr)
        return 130
