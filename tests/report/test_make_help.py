"""`make help` lists every target, one line each, from the makefiles' `##` annotations: every
.PHONY target of make's own database is in it with a description, every listed name is a
target make has a rule for, and every `make TARGET` README.md names is in it."""
import os
import re
import subprocess

from rsupport import ROOT


def _make(*args):
    return subprocess.run(["make", "--no-print-directory", "-s", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def _help():
    r = _make("help")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("Targets")
    rows = {}
    for ln in lines[1:]:
        m = re.match(r"^  (\S+)\s{2,}(\S.*)$", ln)
        assert m, f"make help: line not 'target  description': {ln!r}"
        rows[m.group(1)] = m.group(2)
    return rows


def _database():
    """(phony targets, targets with a rule) from make -p (the makefiles as make read them)."""
    r = _make("-p", "-n", "help")
    db = r.stdout
    phony = set()
    for ln in db.splitlines():
        if ln.startswith(".PHONY:"):
            phony |= set(ln.split(":", 1)[1].split())
    rules = set(re.findall(r"^([A-Za-z0-9_.-]+):", db, flags=re.M))
    return phony, rules


def test_every_phony_target_is_listed_with_a_description():
    rows = _help()
    phony, rules = _database()
    assert phony, "no .PHONY targets in make's database"
    assert sorted(phony - set(rows)) == [], "targets missing from make help"
    undescribed = sorted(t for t, d in rows.items() if d.startswith("(no description"))
    assert undescribed == [], ("targets without a '## what it does' annotation (on the rule line, or a "
                               f"'## name: ...' line, e.g. in mk/help.mk): {undescribed}")
    assert sorted(set(rows) - rules) == [], "make help lists names make has no rule for"


def test_readme_targets_and_make_help_agree():
    rows = _help()
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        text = fh.read()
    # `make X`, `make VAR=v X`, `make X Y`, in code blocks and code spans (not the prose's "make sure")
    code = re.findall(r"```.*?```", text, flags=re.S)
    code += re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
    named = set()
    for c in code:
        for m in re.finditer(r"(?:^|[\s`])make((?:\s+-?[A-Z_]+=\S+|\s+-j\d*)*)((?:\s+[a-z][a-z0-9-]*)+)", c, flags=re.M):
            named |= set(m.group(2).split())
    assert named, "README.md names no make target"
    assert sorted(named - set(rows)) == [], "README.md names targets make help does not list"
    # and the other way: README's command table points at make help for the full list
    assert "make help" in text


def test_the_check_names_an_unannotated_target(tmp_path):
    mk = tmp_path / "x.mk"
    mk.write_text(".PHONY: alpha beta\nalpha: ## does alpha\n\ttrue\nbeta:\n\ttrue\n## gamma: no rule\n")
    r = subprocess.run(["python3", os.path.join(ROOT, "tools", "make_help.py"), "--check", str(mk)],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert "target beta" in r.stderr and "has no '## what it does' annotation" in r.stderr
    assert "annotation for gamma" in r.stderr and "alpha" not in r.stderr
