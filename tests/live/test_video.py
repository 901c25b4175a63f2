"""A session's video (hil/run --video; tools/liveview/replay.py, MuJoCo off-screen): the file is
in the session folder, ffprobe counts exactly the frames its duration and frame rate give
(floor((t_last - t_first) * fps) + 1, t from the ground-truth log's ticks), and the arm moves
between the first and the middle frame.  A GIF the same way, at another frame rate."""
import json
import math
import os
import subprocess
import tempfile

import numpy as np

import livecommon as lc

from hil.runner import lcmlog, telemetry


def ffprobe_frames(path: str) -> tuple[int, str]:
    r = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                        "stream=nb_read_frames,codec_name", "-of", "json", path],
                       capture_output=True, text=True, check=True)
    s = json.loads(r.stdout)["streams"][0]
    return int(s["nb_read_frames"]), s["codec_name"]


def expected_frames(session: str, fps: float) -> int:
    ev = [e for e in lcmlog.read(os.path.join(session, "truth.lcmlog")) if e.channel == telemetry.TRUTH_CHANNEL]
    ticks = telemetry._type("plant_truth_t").decode([e.data for e in ev])["tick"]
    return int(math.floor((int(ticks.max()) - int(ticks.min())) / 1000.0 * fps + 1e-9)) + 1


def frame(path: str, k: int, w: int, h: int) -> np.ndarray:
    r = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-vf", f"select=eq(n\\,{k})", "-vframes", "1",
                        "-f", "rawvideo", "-pix_fmt", "rgb24", "-"], capture_output=True, check=True)
    return np.frombuffer(r.stdout, dtype=np.uint8).reshape(h, w, 3).astype(int)


def test_session_video_frame_count():
    with tempfile.TemporaryDirectory() as d:
        s = os.path.join(d, "s")
        r = lc.run_session(s, "--video")
        mp4 = os.path.join(s, "video.mp4")
        assert os.path.isfile(mp4), f"hil/run --video wrote no {mp4}: {r.stdout[-500:]}"
        n, codec = ffprobe_frames(mp4)
        want = expected_frames(s, 30.0)
        print(f"{mp4}: {n} frames ({codec}), expected {want}")
        assert codec == "h264" and n == want, f"{mp4}: {n} {codec} frames; expected {want} h264 frames at 30 fps"
        # the session returns to its start pose at the end: the arm is compared mid-session
        first, mid = frame(mp4, 0, 640, 480), frame(mp4, n // 2, 640, 480)
        moved = float(np.mean(np.abs(first - mid)))
        assert first.mean() > 20 and moved > 1.0, \
            f"the video looks static or blank (mean {first.mean():.1f}, first-middle difference {moved:.2f})"
        print(f"mean level {first.mean():.1f}, first-middle difference {moved:.2f}")

        gif = os.path.join(s, "small.gif")
        r = subprocess.run([lc.PY, "-m", "tools.liveview.replay", s, "--out", "small.gif", "--fps", "12.5",
                            "--size", "320x240", "--build", lc.BUILD], cwd=lc.ROOT, capture_output=True, text=True)
        assert r.returncode == 0, f"replay --out small.gif: {r.stderr}"
        n, codec = ffprobe_frames(gif)
        want = expected_frames(s, 12.5)
        assert codec == "gif" and n == want, f"{gif}: {n} {codec} frames; expected {want} gif frames at 12.5 fps"


def test_replay_refuses_bad_input():
    r = subprocess.run([lc.PY, "-m", "tools.liveview.replay", "/nonexistent/session"], cwd=lc.ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 2 and "/nonexistent/session" in r.stderr, r.stderr
    with tempfile.TemporaryDirectory() as d:
        for out, msg in (("v.avi", "expected a .mp4 or .gif"), ("v.mp4", "truth.lcmlog does not exist")):
            r = subprocess.run([lc.PY, "-m", "tools.liveview.replay", d, "--out", out], cwd=lc.ROOT,
                               capture_output=True, text=True)
            assert r.returncode == 1 and msg in r.stderr, f"--out {out}: exit {r.returncode}, {r.stderr}"


def test_follow_a_session_live_in_the_viewer():
    """replay --follow (make follow) shows a running session's ground truth in MuJoCo's viewer
    window (under Xvfb) from SCARA_TRUTH on LCM, and ends by itself after the last message."""
    with tempfile.TemporaryDirectory() as d:
        s = os.path.join(d, "s")
        lc.run_session(s)
        url = lc.free_url()
        with lc.xvfb() as display:
            p = lc.Started([lc.PY, "-m", "tools.liveview.replay", s, "--build", lc.BUILD, "--follow", url],
                           "following", env=dict(os.environ, DISPLAY=display))
            p.wait_ready(90)
            lc.play_log(url, os.path.join(s, "truth.lcmlog"), p, times=1)
            rc = p.finish(60)
        got = [ln for ln in p.lines if ln.startswith("replay: followed")]
        assert rc == 0 and got, f"replay --follow exited {rc}:\n" + "\n".join(p.lines[-20:])
        n = int(got[-1].split()[2])
        print(got[-1])
        assert 1000 <= n <= 3924, f"followed {n} messages of the 3 924 played"
