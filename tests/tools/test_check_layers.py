"""tools/check_layers.py: the tree keeps its layers (docs/architecture.md), and the checker
finds each kind of breach in a tree built to have it."""
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TOOL = os.path.join(ROOT, "tools", "check_layers.py")
sys.path.insert(0, os.path.join(ROOT, "tools"))
import check_layers  # noqa: E402


def run(root):
    return subprocess.run([sys.executable, TOOL, "--root", str(root)], capture_output=True, text=True)


def test_the_tree_keeps_its_layers():
    r = run(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert ", 0 breaches" in r.stdout and int(r.stdout.split(" folders, ")[1].split()[0]) > 100


def fake(tmp_path, files):
    for folder in check_layers.ALLOWED:
        (tmp_path / folder).mkdir(parents=True, exist_ok=True)
    for rel, text in files.items():
        (tmp_path / rel).write_text(text)
    return tmp_path


def test_each_breach_is_found(tmp_path):
    root = fake(tmp_path, {
        "firmware/core/ctl.h": "", "hil/bus/transport.h": "", "hil/bus/can_e2e.h": "",
        "firmware/node/node.h": "",
        "firmware/core/ctl.c": '#include "ctl.h"\n#include "transport.h"\n',       # core -> bus
        "firmware/node/node.c": '#include "can_e2e.h"\n#include "transport.h"\n',  # host half
        "hil/bus/transport.c": '#include "ctl.h"\n',                               # bus -> core
        "sim/plant.cc": '#include "nowhere.h"\n',                                  # unknown header
    })
    r = run(root)
    assert r.returncode == 1
    out = r.stdout
    assert 'firmware/core/ctl.c:2: includes "transport.h" (hil/bus)' in out
    assert 'firmware/node/node.c:2: includes "transport.h" (hil/bus, host half)' in out
    assert 'hil/bus/transport.c:1: includes "ctl.h" (firmware/core)' in out
    assert 'sim/plant.cc:1: includes "nowhere.h", a header of no product folder' in out
    assert "firmware/core/ctl.c:1" not in out and "node.c:1" not in out  # allowed ones pass
    assert ", 4 breaches" in out


def test_a_missing_folder_is_a_usage_error(tmp_path):
    r = run(tmp_path)
    assert r.returncode == 2 and "no folder firmware/core" in r.stderr


def test_readme_layout_matches_the_architecture():
    """The README's layout table names existing folders, and covers every folder of the layers
    table (a folder is covered by its own row or its parent's)."""
    import re
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    table = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = [p.rstrip("/") for cell in re.findall(r"^\| (`[^|]+`) \|", table, re.M)
            for p in re.findall(r"`([^`]+)`", cell)]
    assert len(rows) >= 10, rows
    for p in rows:
        assert os.path.isdir(os.path.join(ROOT, p)), f"README layout names {p}/, which does not exist"
    arch = open(os.path.join(ROOT, "docs", "architecture.md"), encoding="utf-8").read()
    for folder in check_layers.ALLOWED:
        parts = folder.split("/")
        assert any("/".join(parts[:k]) in rows for k in range(len(parts), 0, -1)), \
            f"{folder} is in no row of the README's layout table"
        assert f"`{folder}`" in arch, f"docs/architecture.md's layers table has no row for {folder}"
