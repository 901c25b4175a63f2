"""The session's processes and their command lines (the contract in docs/scenarios.md).

Binaries (built by `make`; each can be overridden by an environment variable, e.g. to run a
firmware built elsewhere):
  firmware   $(BUILD)/bin/scara-fc      SCARA_FIRMWARE
  plant      $(BUILD)/bin/scara-plant   SCARA_PLANT
  loopback   $(BUILD)/bin/scara-sil     SCARA_SIL   (plant + firmware in one process)
An override may be a command with arguments (split like a shell would, no expansion).
"""
from __future__ import annotations

import os
import shlex

from . import scenario
from .params import ROOT

BINARIES = {"firmware": ("bin/scara-fc", "SCARA_FIRMWARE"),
            "plant": ("bin/scara-plant", "SCARA_PLANT"),
            "sil": ("bin/scara-sil", "SCARA_SIL")}

# file names inside the session folder
F_SCENARIO = "scenario.toml"
F_PARAMS = "firmware.params"
F_ILC = "ilc_table.bin"
F_TELEMETRY = "telemetry.lcmlog"
F_TRUTH = "truth.lcmlog"
F_CANDUMP = "bus.candump"
F_WORKPIECE = "workpiece.wp"
F_PLANT_CFG = "plant.cfg"  # written when the scenario has plant faults: plant.config + fault.* keys


def command(role: str, build: str) -> tuple[list[str], str | None]:
    """(argv prefix, make target or None when overridden by the environment)."""
    rel, env = BINARIES[role]
    if os.environ.get(env):
        return shlex.split(os.environ[env]), None
    return [os.path.join(ROOT, build, rel)], os.path.join(build, rel)


def fault_args(sc, frame_senders: dict[str, str] | None, role: str) -> list[str]:
    """--fault SPEC for the frame faults whose frame this process sends.

    SPEC = KIND:FRAME:every=N:count=M:from=T[:delay=K]   (count 0 = unlimited, T in simulated
    seconds, K ticks for delay_frame)
    """
    from hil.runner.scenario import FRAME_FAULTS
    out = []
    for f in sc.faults:
        if f["kind"] not in FRAME_FAULTS:
            continue
        sender = (frame_senders or {}).get(f["frame"])
        mine = (role == "sil" or
                (role == "firmware" and sender == "Controller") or
                (role == "plant" and sender not in (None, "Controller")) or
                (sender is None and role == "plant"))
        if mine:
            spec = f"{f['kind']}:{f['frame']}:every={f['every']}:count={f['count']}:from={f['at_s']:g}"
            if f["kind"] == "delay_frame":
                spec += f":delay={f.get('delay_ticks', 1)}"
            out += ["--fault", spec]
    return out


def workpiece_args(sc, session: str) -> list[str]:
    wp = sc.workpiece
    if wp["name"] is not None:
        a = ["--workpiece", wp["name"]]
        if wp["x_mm"] is not None:
            a += ["--workpiece-pose", f"{wp['x_mm']:g},{wp['y_mm']:g},{wp['phi_deg']:g}"]
        return a
    return ["--workpiece", os.path.join(session, F_WORKPIECE)]


def workpiece_file(sc) -> str | None:
    """The plant's workpiece file (sim/models/workpieces/*.wp syntax) for a user workpiece."""
    wp = sc.workpiece
    if wp["name"] is not None:
        return None
    lines = [f"# user workpiece of scenario {sc.path}", f"name = {sc.name}", f"material = {wp['material']}"]
    if wp["mjcf"] is not None:
        lines += ["shape = mjcf", f"file = {wp['mjcf']}"]
    else:
        ol = wp["outline"]
        lines.append(f"shape = {ol['kind']}")
        if ol["kind"] == "polygon":
            lines.append("points_mm = " + "; ".join(f"{x:g} {y:g}" for x, y in ol["points_mm"]))
            lines.append(f"fillet_mm = {ol['fillet_mm']:g}")
        elif ol["kind"] == "circle":
            lines.append(f"radius_mm = {ol['radius_mm']:g}")
        else:
            lines += [f"a_mm = {ol['a_mm']:g}", f"b_mm = {ol['b_mm']:g}"]
    lines.append(f"pose = {wp['x_mm']:g} {wp['y_mm']:g} {wp['phi_deg']:g}")
    return "\n".join(lines) + "\n"


def udp_ports_in_use() -> set[int]:
    ports = set()
    for f in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            with open(f, encoding="ascii") as fh:
                for ln in fh.readlines()[1:]:
                    ports.add(int(ln.split()[1].rsplit(":", 1)[1], 16))
        except (OSError, IndexError, ValueError):
            pass
    return ports


def session_transport(sc) -> str:
    """The transport URL of this session.  `lcm` (no URL in the scenario) gets the default
    multicast group on a UDP port no other socket on this machine uses: two sessions on one
    group and port would see each other's frames (a second controller on the bus), so
    concurrent sessions (CI, several users, the test suite) each get their own port.  An
    explicit `lcm:<url>` is used exactly as given."""
    if not (sc.transport_kind == "lcm" and sc.raw.get("transport", "lcm") == "lcm"):
        return sc.transport
    return f"lcm:udpm://239.255.76.67:{free_udp_port(17000, 27000, 'the LCM tunnel')}?ttl=0"


def free_udp_port(lo: int, hi: int, what: str) -> int:
    """A UDP port in lo .. hi-1 that no socket on this machine uses, chosen at random."""
    import random
    used = udp_ports_in_use()
    rng = random.Random(os.getpid() ^ int.from_bytes(os.urandom(4), "little"))
    for _ in range(200):
        port = rng.randrange(lo, hi)
        if port not in used:
            return port
    raise RuntimeError(f"no free UDP port for {what} in {lo}-{hi - 1}")


def session_cpu(sc) -> int | None:
    """The CPU both processes of the session are pinned to (scenario `timing.cpu`), or None.
    `auto` pins a session (both processes over a bus, or both threads of scara-sil on loopback)
    to one CPU of the runner's own affinity set chosen by process id (so concurrent sessions
    spread over the CPUs): in lockstep each tick's hand-over is then a context switch, in real
    time the loop keeps its CPU's caches and the processes hand over without a cross-CPU wake-up
    (docs/realtime.md).  An explicit CPU that is not in the affinity set is refused."""
    want = sc.timing.get("cpu", "auto")
    allowed = sorted(os.sched_getaffinity(0))
    if want == "none":
        return None
    if want == "auto":
        return allowed[os.getpid() % len(allowed)]
    cpu = int(want)
    if cpu not in allowed:
        raise RuntimeError(f"timing.cpu = {want}: CPU {cpu} is not available to this process; "
                           f"expected one of {', '.join(map(str, allowed))}, 'auto' or 'none'")
    return cpu


def common_args(sc) -> list[str]:
    a = ["--transport", sc.transport, "--timing", sc.timing["mode"], "--seed", str(sc.seed)]
    cpu = session_cpu(sc)
    if cpu is not None:
        a += ["--cpu", str(cpu)]
    return a


def rt_args(sc, role: str) -> list[str]:
    """--rt-priority of a real-time session (docs/realtime.md): the firmware at timing.rt_priority,
    the plant one below, so that the plant's physics step never delays the controller's tick on
    a shared CPU (SCHED_FIFO does not preempt within a priority); scara-sil gets rt_priority and
    runs its plant thread one below."""
    p = sc.timing.get("rt_priority", 0)
    if sc.timing["mode"] != "realtime" or p <= 0:
        return []
    return ["--rt-priority", str(max(1, p - 1) if role == "plant" else p)]


def firmware_args(sc, session: str, build: str = "build") -> list[str]:
    a = ["--params", os.path.join(session, F_PARAMS),
         "--repetitions", str(sc.task["repetitions"]),
         "--ilc-table", os.path.join(session, F_ILC),
         "--telemetry-log", os.path.join(session, F_TELEMETRY),
         "--candump", os.path.join(session, F_CANDUMP)]
    if sc.controller.get("target") == "pil":
        a += ["--pil", pil_command(build), "--pil-stats", os.path.join(session, F_PIL)]
    return a


# processor-in-the-loop (controller.target = "pil", docs/pil.md): the target image and the
# emulator; the image's UART0 is QEMU's stdio (no monitor, no mux: the link is binary), the
# semihosting console goes to stderr (the firmware's log)
PIL_IMAGE = "cortex-m/scara-fc-pil.elf"
F_PIL = "pil.json"


def pil_command(build: str) -> str:
    """The target's command line; SCARA_PIL_CMD overrides it (IMAGE in it = the image's path)."""
    image = os.path.join(ROOT, build, PIL_IMAGE)
    if os.environ.get("SCARA_PIL_CMD"):
        return os.environ["SCARA_PIL_CMD"].replace("IMAGE", shlex.quote(image))
    return ("qemu-system-arm -M mps2-an386 -display none -monitor none -chardev stdio,id=pil,signal=off "
            "-serial chardev:pil -semihosting-config enable=on,target=native -icount shift=0 "
            f"-kernel {shlex.quote(image)}")


def plant_config_file(sc, session: str) -> str | None:
    """The plant parameter file of the session: plant.config as it is, or, with plant faults
    ([[faults]] of scenario.PLANT_FAULTS), session/plant.cfg: plant.config's lines (a relative
    model path made absolute: relative paths are the file's own) and the faults' fault.* lines."""
    lines = scenario.plant_fault_lines(sc.faults)
    cfg = sc.plant.get("config")
    if not lines:
        return cfg
    text = [f"# plant parameters of session {sc.name}: plant.config and the scenario's plant faults"]
    if cfg:
        base = os.path.dirname(os.path.abspath(cfg))
        with open(cfg, encoding="utf-8") as fh:
            for ln in fh.read().splitlines():
                k, eq, v = ln.partition("=")
                val = v.split("#", 1)[0].strip()
                if eq and k.strip() == "model.scara" and val and not val.startswith("/"):
                    ln = f"model.scara = {os.path.join(base, val)}"
                text.append(ln)
    text += lines
    path = os.path.join(session, F_PLANT_CFG)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(text) + "\n")
    return path


def plant_args(sc, session: str) -> list[str]:
    a = workpiece_args(sc, session) + ["--truth-log", os.path.join(session, F_TRUTH)]
    cfg = plant_config_file(sc, session)
    if cfg:
        a += ["--plant-config", cfg]  # plant.config in place: its relative paths are its own
    st = sc.start
    if st["x_mm"] is not None:
        a += ["--start", f"{st['x_mm'] / 1000.0:g},{st['y_mm'] / 1000.0:g}"]
    if st["elbow"] is not None:
        a += ["--elbow", "1" if st["elbow"] == "up" else "-1"]
    return a


# live view (docs/live-view.md): `hil/run --live [URL]` publishes the controller's telemetry and
# the plant's ground truth on LCM while the session runs (opt-in); the logs keep every tick
LIVE_URL = "udpm://239.255.76.67:7667?ttl=0"  # LCM's default group and port, TTL 0: this host only
LIVE_EVERY_LOCKSTEP = 10  # lockstep runs ~20x faster than real time: every 10th tick (100 Hz sim.)


def live_args(sc, role: str, url: str | None, every: int | None) -> list[str]:
    """--publish / --publish-truth / --publish-every for a live session (url None: no live view).
    `every` None: every tick in real time, every LIVE_EVERY_LOCKSTEP-th in lockstep."""
    if url is None:
        return []
    n = every if every is not None else (1 if sc.timing["mode"] == "realtime" else LIVE_EVERY_LOCKSTEP)
    a = ["--publish-every", str(n)]
    if role in ("plant", "sil"):
        a += ["--publish-truth", url]
    if role in ("firmware", "sil"):
        a += ["--publish", url]
    return a


def check_live_url(url: str) -> str | None:
    """None when `url` is a UDP multicast LCM URL with an explicit TTL, else the reason."""
    import re
    if not re.fullmatch(r"udpm://[0-9.]+:[0-9]{1,5}\?(.*&)?ttl=[0-9]+(&.*)?", url):
        return (f"value '{url}' is not allowed; expected an LCM multicast URL with its TTL, e.g. "
                f"'{LIVE_URL}' (ttl=0: this host only)")
    return None
