"""Replay a session's ground truth in its MuJoCo scene (docs/live-view.md): as a video file
rendered off-screen (MP4 or GIF, into the session folder by default), or in a window.

    python -m tools.liveview.replay SESSION [--out video.mp4] [--fps 30] [--speed 1]
    python -m tools.liveview.replay SESSION --window              (needs a display)
    hil/run SCENARIO --video [FILE]                               (the same, after the session)

The scene is the plant's own (`plant_info --scene`: the arm of the session's plant config, the
workpiece at its pose, its outline as thin walls); the joint angles are the plant's ground
truth (truth.lcmlog, channel SCARA_TRUTH, one message per 1 ms tick).  Frame k shows simulated
time t0 + k * speed / fps, k = 0 .. floor((t_last - t0) * fps / speed): a 3.9 s session at
30 fps is 118 frames.  Rendering is off-screen with MuJoCo's Python bindings (MUJOCO_GL=osmesa
by default, or egl); frames are encoded by ffmpeg.  Exit status 0, 1 on a failure (named), 2 on
a bad command line.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from hil.runner import lcmlog, lcmtype, procs, telemetry  # noqa: E402


class ReplayError(Exception):
    pass


def scene_xml(session: str, build_dir: str = "build") -> str:
    """The session's MuJoCo scene (MJCF text) from its scenario.json, by plant_info --scene."""
    sj = os.path.join(session, "scenario.json")
    try:
        with open(sj, encoding="utf-8") as fh:
            sc = json.load(fh)
    except (OSError, ValueError) as e:
        raise ReplayError(f"{sj}: cannot read the session's scenario ({e}); is {session} a session folder?") from None
    wp = sc.get("workpiece") or {}
    if wp.get("name"):
        args = [wp["name"]]
        if wp.get("x_mm") is not None:
            args += ["--pose", f"{wp['x_mm']:g},{wp['y_mm']:g},{wp['phi_deg']:g}"]
    else:
        args = [os.path.join(session, procs.F_WORKPIECE)]
    cfg = (sc.get("plant") or {}).get("config")
    if cfg:
        args += ["--plant-config", cfg if os.path.isabs(cfg) else os.path.join(ROOT, cfg)]
    tool = os.path.join(ROOT, build_dir, "sim", "plant_info")
    if not os.access(tool, os.X_OK):
        raise ReplayError(f"{tool} does not exist (run `make BUILD={build_dir}`)")
    r = subprocess.run([tool, "--scene", *args], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        raise ReplayError(f"plant_info --scene {' '.join(args)} failed: {r.stderr.strip()}")
    return r.stdout


def truth(session: str):
    """(ticks, q [n x 2], fn_true [n], tip [n x 2]) of the session's ground truth, in tick order."""
    path = os.path.join(session, procs.F_TRUTH)
    if not os.path.isfile(path):
        raise ReplayError(f"{path} does not exist: no ground truth to replay")
    try:
        ev = [e for e in lcmlog.read(path, truncated_ok=True) if e.channel == telemetry.TRUTH_CHANNEL]
        a = telemetry._type("plant_truth_t").decode([e.data for e in ev], telemetry.TRUTH_CHANNEL)
    except (lcmlog.LogError, lcmtype.LcmTypeError) as e:
        raise ReplayError(f"{path}: {e}") from None
    if len(a) < 2:
        raise ReplayError(f"{path}: {len(a)} ground-truth message(s); expected at least 2")
    import numpy as np
    order = np.argsort(a["tick"], kind="stable")
    a = a[order]
    fn = np.where(a["in_contact"] != 0, np.sum(a["contact_force"] * a["contact_normal"], axis=1), 0.0)
    return a["tick"].astype(np.int64), a["q"].astype(float), fn, a["tip"].astype(float)


def frame_count(duration_s: float, fps: float, speed: float = 1.0) -> int:
    return int(math.floor(duration_s * fps / speed + 1e-9)) + 1


# for the video only: a floor under the workpiece walls (their bottom is at z = -0.072 m) and a light
_STAGE = ('    <light pos="0.3 0 1.6" dir="0 0 -1" diffuse="0.8 0.8 0.8"/>\n'
          '    <geom type="plane" size="1.2 1.2 0.01" pos="0 0 -0.075" rgba="0.18 0.2 0.24 1"/>\n')


def _model(xml: str, extra: str = ""):
    import mujoco
    if extra:
        at = xml.rfind("</worldbody>")
        if at < 0:
            raise ReplayError("the scene has no </worldbody>")
        xml = xml[:at] + extra + xml[at:]
    with tempfile.TemporaryDirectory() as d:  # from a file: the scene's relative paths (none today)
        p = os.path.join(d, "scene.xml")
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(xml)
        m = mujoco.MjModel.from_xml_path(p)
    if m.nq < 2:
        raise ReplayError(f"the scene has {m.nq} position coordinate(s); expected the arm's 2 joints")
    return m


def _camera_xml(mujoco, m, d, q) -> str:
    """A camera from above (tilted 15 deg), on the box around every body of the arm over the
    whole session (sampled).  In the scene rather than an MjvCamera: the 2.3 bindings' writes to
    MjvCamera.lookat[k] set all three coordinates."""
    import numpy as np
    pts = []
    for i in np.linspace(0, len(q) - 1, min(len(q), 50)).astype(int):
        d.qpos[:2] = q[i]
        mujoco.mj_kinematics(m, d)
        pts.append(np.array(d.xpos[:, :2]))
        pts.append(np.array(d.site_xpos[:, :2]))
    p = np.concatenate(pts)
    lo, hi = p.min(axis=0) - 0.08, p.max(axis=0) + 0.08  # the links' radius and a margin
    dist = 1.25 * float(max(hi[0] - lo[0], hi[1] - lo[1])) + 0.1  # 45 deg field of view
    a = math.radians(15.0)
    cx, cy, cz = 0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), -0.06
    return (f'    <camera name="replay" pos="{cx:.4f} {cy - dist * math.sin(a):.4f} {cz + dist * math.cos(a):.4f}" '
            f'xyaxes="1 0 0 0 {math.cos(a):.5f} {math.sin(a):.5f}"/>\n')


def render_session(session: str, out: str, fps: float = 30.0, speed: float = 1.0, width: int = 640,
                   height: int = 480, build_dir: str = "build", label: bool = True) -> str:
    """Writes the video `out` (.mp4 or .gif; relative: inside the session folder); returns its path."""
    if not (0 < fps <= 240 and 0 < speed <= 1000 and 16 <= width <= 4096 and 16 <= height <= 4096):
        raise ReplayError(f"fps {fps:g}, speed {speed:g}, size {width}x{height}: expected 0 < fps <= 240, "
                          f"0 < speed <= 1000, 16 .. 4096 pixels")
    if width % 2 or height % 2:
        raise ReplayError(f"size {width}x{height}: expected even numbers (H.264, yuv420p)")
    out = out if os.path.isabs(out) else os.path.join(session, out)
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".mp4", ".gif"):
        raise ReplayError(f"{out}: expected a .mp4 or .gif file name")
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        raise ReplayError("ffmpeg not found (Debian package ffmpeg; `make deps`)")
    ticks, q, fn, tip = truth(session)
    xml = scene_xml(session, build_dir)
    os.environ.setdefault("MUJOCO_GL", "osmesa")
    if os.environ["MUJOCO_GL"] == "egl":
        os.environ.setdefault("EGL_PLATFORM", "surfaceless")
    try:
        import mujoco
    except ImportError as e:
        raise ReplayError(f"the MuJoCo Python bindings are missing ({e}; tools/requirements.txt, `make deps`)") from None
    import numpy as np
    m = _model(xml)
    # the links half transparent (the scene's default geom colour): the probe and the contact
    # under link 2 stay visible from above
    seen_through = xml.replace('<geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>',
                               '<geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 0.45"/>', 1)
    m = _model(seen_through, _STAGE + _camera_xml(mujoco, m, mujoco.MjData(m), q))
    d = mujoco.MjData(m)
    t0, t1 = ticks[0] / 1000.0, ticks[-1] / 1000.0
    n = frame_count(t1 - t0, fps, speed)
    times = t0 + np.arange(n) * speed / fps
    idx = np.clip(np.searchsorted(ticks, np.round(times * 1000.0).astype(np.int64), side="right") - 1, 0, len(ticks) - 1)
    enc = ([ffmpeg, "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
            "-r", f"{fps:g}", "-i", "-"] +
           (["-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "veryfast"] if ext == ".mp4" else
            ["-vf", "split[a][b];[a]palettegen[p];[b][p]paletteuse"]) + [out + ".part" + ext])
    try:
        renderer = mujoco.Renderer(m, height, width)
    except Exception as e:  # the GL back end's own exception types
        raise ReplayError(f"off-screen rendering failed with MUJOCO_GL={os.environ['MUJOCO_GL']}: {e} "
                          f"(Debian libosmesa6 for osmesa, libegl1 + Mesa for egl)") from None
    draw = None
    if label:
        from PIL import Image, ImageDraw
        draw = (Image, ImageDraw)
    p = subprocess.Popen(enc, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for k in range(n):
            i = idx[k]
            d.qpos[:2] = q[i]
            mujoco.mj_forward(m, d)
            renderer.update_scene(d, camera="replay")
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0  # software GL: 3x faster
            img = renderer.render()
            if draw:
                im = draw[0].fromarray(img)
                draw[1].Draw(im).text((8, 8), f"{os.path.basename(os.path.normpath(session))}  t = {ticks[i] / 1000.0:6.3f} s"
                                      f"  true fn = {fn[i]:5.1f} N", fill=(255, 255, 255))
                img = np.asarray(im)
            p.stdin.write(np.ascontiguousarray(img, dtype=np.uint8).tobytes())
        p.stdin.close()
        err = p.stderr.read().decode(errors="replace")
        if p.wait() != 0:
            raise ReplayError(f"ffmpeg failed (exit {p.returncode}): {err.strip()}")
    except BrokenPipeError:
        p.wait()
        raise ReplayError(f"ffmpeg stopped early (exit {p.returncode}): "
                          f"{p.stderr.read().decode(errors='replace').strip()}") from None
    finally:
        del renderer  # its GL context is freed now, not at interpreter exit
        if p.poll() is None:
            p.kill()
            p.wait()
    os.replace(out + ".part" + ext, out)
    return out


def window(session: str, speed: float = 1.0, build_dir: str = "build") -> None:
    """Plays the ground truth in MuJoCo's viewer (passive window; close it to stop)."""
    import time
    ticks, q, _, _ = truth(session)
    xml = scene_xml(session, build_dir)
    try:
        import mujoco
        import mujoco.viewer
    except ImportError as e:
        raise ReplayError(f"the MuJoCo Python bindings are missing ({e}; `make deps`)") from None
    m = _model(xml)
    d = mujoco.MjData(m)
    with mujoco.viewer.launch_passive(m, d) as v:
        start = time.monotonic()
        i = 0
        while v.is_running() and i < len(ticks):
            t = (time.monotonic() - start) * speed + ticks[0] / 1000.0
            while i + 1 < len(ticks) and ticks[i + 1] / 1000.0 <= t:
                i += 1
            d.qpos[:2] = q[i]
            mujoco.mj_forward(m, d)
            v.sync()
            if i + 1 >= len(ticks):
                break
            time.sleep(1.0 / 60.0)


def follow(session: str, url: str, build_dir: str = "build", idle_s: float = 5.0) -> int:
    """Follows a running session live in MuJoCo's viewer: the arm at the joint angles of the
    latest SCARA_TRUTH message on `url` (hil/run --live).  Ends when the window is closed, or
    `idle_s` after the last message once some came; returns how many messages it showed."""
    import time
    from tools.liveview.listen import Listener
    xml = scene_xml(session, build_dir)  # hil/run writes scenario.json before the processes start
    try:
        import mujoco
        import mujoco.viewer
    except ImportError as e:
        raise ReplayError(f"the MuJoCo Python bindings are missing ({e}; `make deps`)") from None
    if procs.check_live_url(url):
        raise ReplayError(f"--follow: {procs.check_live_url(url)}")
    m = _model(xml)
    d = mujoco.MjData(m)
    latest: list = []
    count = [0, 0]  # messages, undecodable
    typ = telemetry._type("plant_truth_t")

    def on_truth(ch, data):
        try:
            latest[:] = [typ.decode([data], ch)[0]["q"].astype(float)]
            count[0] += 1
        except lcmtype.LcmTypeError:
            count[1] += 1
    sub = Listener(url, telemetry.TRUTH_CHANNEL, on_truth)
    print(f"replay: following {telemetry.TRUTH_CHANNEL} on {url}", flush=True)
    try:
        with mujoco.viewer.launch_passive(m, d) as v:
            seen, last_t = 0, time.monotonic()
            while v.is_running():
                if count[0] != seen:
                    seen, last_t = count[0], time.monotonic()
                    d.qpos[:2] = latest[0]
                    mujoco.mj_forward(m, d)
                    v.sync()
                elif seen and time.monotonic() - last_t > idle_s:
                    break
                time.sleep(1.0 / 60.0)
    finally:
        sub.close()
    if count[1]:
        raise ReplayError(f"{count[1]} undecodable message(s) on {telemetry.TRUTH_CHANNEL}")
    return count[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.liveview.replay", description=__doc__.split("\n")[0])
    ap.add_argument("session", help="session folder (hil/run --out)")
    ap.add_argument("--out", default="video.mp4", help="video file, .mp4 or .gif; relative: in the session folder (video.mp4)")
    ap.add_argument("--fps", type=float, default=30.0, help="frames per second of the video (30)")
    ap.add_argument("--speed", type=float, default=1.0, help="simulated seconds per video second (1)")
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels, even (640x480)")
    ap.add_argument("--build", default=os.environ.get("BUILD", "build"), help="make BUILD folder with sim/plant_info (build)")
    ap.add_argument("--no-label", action="store_true", help="no time / force text on the frames")
    ap.add_argument("--window", action="store_true", help="play in MuJoCo's viewer window instead (needs a display)")
    ap.add_argument("--print-scene", action="store_true", help="print the session's MJCF scene and exit (make viewer)")
    ap.add_argument("--follow", nargs="?", const=procs.LIVE_URL, metavar="URL",
                    help="follow the running session live in the viewer window (hil/run --live; default URL "
                    f"{procs.LIVE_URL}); ends 5 s after its last message")
    a = ap.parse_args(argv)
    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        print(f"replay: --size '{a.size}': expected WIDTHxHEIGHT, e.g. 640x480", file=sys.stderr)
        return 2
    if not os.path.isdir(a.session):
        print(f"replay: {a.session}: no such session folder", file=sys.stderr)
        return 2
    try:
        if a.print_scene:
            sys.stdout.write(scene_xml(a.session, a.build))
            return 0
        if a.follow:
            n = follow(a.session, a.follow, a.build)
            print(f"replay: followed {n} ground-truth message(s)")
            return 0
        if a.window:
            window(a.session, a.speed, a.build)
            return 0
        path = render_session(a.session, a.out, a.fps, a.speed, w, h, a.build, not a.no_label)
    except ReplayError as e:
        print(f"replay: {e}", file=sys.stderr)
        return 1
    ticks = truth(a.session)[0]
    n = frame_count((ticks[-1] - ticks[0]) / 1000.0, a.fps, a.speed)
    print(f"replay: {path}: {n} frames at {a.fps:g} fps ({(ticks[-1] - ticks[0]) / 1000.0:.3f} s simulated, "
          f"speed {a.speed:g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
