"""report.html in a real headless browser (Debian's chromium): every plot the report names is an
<img> that loads (naturalWidth > 0, checked by the page itself after load), and the screenshot
is not blank.  The same check on a page with one image missing must fail, or it proves nothing."""
import json
import os
import re
import subprocess

import numpy as np

from hil.runner import plots, report

PROBE = ("<script>window.addEventListener('load',()=>{for(const i of document.images){"
         "i.setAttribute('data-loaded',(i.complete&&i.naturalWidth>0)?'yes':'no');"
         "i.setAttribute('data-w',String(i.naturalWidth));}"
         "document.body.setAttribute('data-probe','done');});</script>")


def _chromium(exe, *args, timeout=60):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--hide-scrollbars",
           "--no-first-run", "--user-data-dir=" + args[0], *args[1:]]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _probe(exe, folder, html_text, tmp_path):
    """The DOM of html_text, saved in folder (so the images' relative names resolve), after load."""
    page = os.path.join(folder, ".report-probe.html")
    with open(page, "w", encoding="utf-8") as fh:
        fh.write(html_text.replace("</body>", PROBE + "</body>"))
    try:
        r = _chromium(exe, str(tmp_path / "profile"), "--virtual-time-budget=10000", "--dump-dom",
                      "file://" + page)
    finally:
        os.remove(page)
    assert r.returncode == 0, r.stderr[-2000:]
    assert 'data-probe="done"' in r.stdout, "the page's load event did not run:\n" + r.stdout[:500]
    return {m.group(1): (m.group(2), int(m.group(3))) for m in re.finditer(
        r'<img src="([^"]+)"[^>]*data-loaded="(yes|no)" data-w="(\d+)"', r.stdout)}


def test_report_html_renders_with_every_plot(session_dir, chromium, tmp_path):
    doc = json.loads((session_dir / "report.json").read_text())
    assert doc["files"]["report_html"] == "report.html"
    want = [doc["files"][k] for k, _ in plots.PLOT_FILES]  # all six: the session has ILC and truth
    assert want == [name for _, name in plots.PLOT_FILES]
    html_text = (session_dir / "report.html").read_text()
    # the report's tables are there: a row per repetition and per check
    for c in doc["checks"]:
        assert f"<code>{c['name']}</code>" in html_text
    assert html_text.count("<tr><td class=r>") >= len(doc["repetitions"])
    imgs = _probe(chromium, str(session_dir), html_text, tmp_path)
    assert sorted(imgs) == sorted(want), imgs
    for name, (loaded, width) in imgs.items():
        assert loaded == "yes" and width > 300, (name, loaded, width)
    # a screenshot of the page: not blank (a white page or a broken-image page has ~no variance)
    shot = tmp_path / "shot.png"
    r = _chromium(chromium, str(tmp_path / "profile2"), "--window-size=1200,2400", "--virtual-time-budget=10000",
                  f"--screenshot={shot}", "file://" + str(session_dir / "report.html"))
    assert r.returncode == 0 and shot.is_file(), r.stderr[-2000:]
    import matplotlib.image as mpimg
    img = mpimg.imread(str(shot))[..., :3]
    assert img.shape[:2] == (2400, 1200)
    assert np.std(img) > 0.1, f"screenshot nearly uniform (std {np.std(img):.3f})"
    # colour: the plots' lines (blue measured force, red low-pass) are on the page
    blue = (img[..., 2] > 0.6) & (img[..., 0] < 0.3)
    assert blue.mean() > 0.002, f"no plot colours in the screenshot ({blue.mean():.4f} blue)"


def test_the_probe_sees_a_missing_image(session_dir, chromium, tmp_path):
    html_text = (session_dir / "report.html").read_text().replace('src="path.png"', 'src="no-such-plot.png"')
    imgs = _probe(chromium, str(session_dir), html_text, tmp_path)
    assert imgs["no-such-plot.png"][0] == "no" and imgs["force_error.png"][0] == "yes"


def test_markdown_tables_become_html_tables():
    h = report.markdown_to_html("# T — PASSED\n\n| a | b |\n|---|---:|\n| `x` | **2** |\n\n- k: `f.png`\n")
    assert h.startswith('<h1 class="pass">T — PASSED</h1>')
    assert "<table><tr><th>a</th><th>b</th></tr><tr><td><code>x</code></td><td class=r><strong>2</strong></td></tr></table>" in h
    assert "<ul><li>k: <code>f.png</code></li></ul>" in h
