"""tests of tools/check_core_size.py (issue 16: no file in firmware/core over 500 lines, no
function over 120): the real core passes, and each rule fails on a file made to break it."""
import io
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import check_core_size as ccs  # noqa: E402


def fn(name, body_lines, ret="void"):
    """a function of body_lines + 3 lines (signature, braces)"""
    return f"{ret} {name}(int a)\n{{\n" + "".join(f"    a += {i};\n" for i in range(body_lines)) + "}\n"


def run(tmp_path, files, **kw):
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    out = io.StringIO()
    n = ccs.check([str(tmp_path)], kw.get("max_file", 500), kw.get("max_func", 120),
                  set(kw.get("allow", ())), out=out)
    return n, out.getvalue()


def test_the_core_passes():
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "check_core_size.py"),
                        os.path.join(ROOT, "firmware", "core")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_function_lengths_are_counted_from_name_to_closing_brace(tmp_path):
    (tmp_path / "a.c").write_text("/* x */\n" + fn("f", 3) + "\nstatic int g(void) { return 1; }\n")
    funcs = ccs.functions((tmp_path / "a.c").read_text())
    assert funcs == [("f", 2, 7), ("g", 9, 9)]


def test_a_long_function_fails_and_names_itself(tmp_path):
    n, out = run(tmp_path, {"a.c": fn("short_one", 117) + fn("long_one", 118)})
    assert n == 1
    assert "a.c:121: function long_one is 121 lines, expected at most 120" in out


def test_a_long_file_fails(tmp_path):
    n, out = run(tmp_path, {"b.h": "/* line */\n" * 501})
    assert n == 1 and "b.h:1: 501 lines, expected at most 500 per file" in out


def test_braces_in_comments_strings_structs_and_guards_are_not_functions(tmp_path):
    text = ('#ifdef __cplusplus\nextern "C" {\n#endif\n'
            "typedef struct {\n" + "    int x;\n" * 130 + "} big_t;\n"
            "static const int t[] = {\n" + "    1,\n" * 130 + "};\n"
            '/* { not a brace */\nstatic const char *s = "}{";\nstatic const char c = \'{\';\n'
            + fn("f", 2) +
            "#define M(x) { (x) }\n"
            "#ifdef __cplusplus\n}\n#endif\n")
    n, out = run(tmp_path, {"c.h": text})
    assert n == 0, out
    assert [f[0] for f in ccs.functions(text)] == ["f"]


def test_the_allow_list_excuses_a_file_and_reports_a_stale_entry(tmp_path):
    n, out = run(tmp_path, {"ilc.c": fn("f", 200), "ok.c": fn("g", 1)}, allow={"ilc.c", "ok.c"})
    assert n == 1 and "allow-list entry 'ok.c' is no longer over its limit" in out


def test_unbalanced_braces_are_an_error(tmp_path):
    n, out = run(tmp_path, {"d.c": "void f(void)\n{\n"})
    assert n == 1 and "unbalanced" in out


def test_usage_and_exit_codes(tmp_path):
    (tmp_path / "e.c").write_text(fn("f", 130))
    tool = os.path.join(ROOT, "tools", "check_core_size.py")
    r = subprocess.run([sys.executable, tool, str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 1 and "function f is 133 lines" in r.stdout
    r = subprocess.run([sys.executable, tool], capture_output=True, text=True)
    assert r.returncode == 2
    r = subprocess.run([sys.executable, tool, str(tmp_path / "missing.c")], capture_output=True,
                       text=True)
    assert r.returncode == 1 and "missing.c" in r.stderr


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
