"""hil/run --export csv|parquet|npz: the table round-trips, bit for bit, against the telemetry and
the ground truth decoded straight from the session's LCM logs."""
import os
import sys

import numpy as np
import pytest

from rsupport import HIL_RUN, ROOT, run
from hil.runner import export, lcmlog, telemetry


def _decoded(folder):
    """telemetry_t and plant_truth_t rows decoded directly (not through export.py)."""
    out = {}
    for f, ch, typ in (("telemetry.lcmlog", telemetry.TELEMETRY_CHANNEL, "telemetry_t"),
                       ("truth.lcmlog", telemetry.TRUTH_CHANNEL, "plant_truth_t")):
        evs = lcmlog.read(os.path.join(folder, f))
        out[typ] = telemetry._type(typ).decode([e.data for e in evs if e.channel == ch], ch)
    return out["telemetry_t"], out["plant_truth_t"]


@pytest.mark.parametrize("fmt", export.FORMATS)
def test_export_round_trips(session_dir, fmt):
    path = session_dir / f"session.{fmt}"
    if fmt == "npz":  # through hil/run once; the other formats in process (an interpreter less)
        r = run([HIL_RUN, "--export", fmt, str(session_dir)])
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == str(path)
    else:
        assert export.export(str(session_dir), fmt) == str(path)
    assert path.is_file()
    df = export.load(str(path))
    tel, truth = _decoded(str(session_dir))
    assert len(df) == len(tel) > 8000  # one row per tick
    assert [c for c, *_ in export.columns()] == list(df.columns)
    # every telemetry_t member, bit for bit, with its type
    for _, name, dims in telemetry._type("telemetry_t").members:
        cols = [f"{name}_{k}" for k in range(int(dims[0]))] if dims else [name]
        for k, c in enumerate(cols):
            want = tel[name][:, k] if dims else tel[name]
            got = df[c].to_numpy()
            assert got.dtype == want.dtype.newbyteorder("="), (c, got.dtype, want.dtype)
            assert np.array_equal(got.view(np.uint8), np.ascontiguousarray(want.astype(got.dtype)).view(np.uint8)), c
    # the ground truth joined on the tick
    pos = {int(t): i for i, t in enumerate(truth["tick"])}
    idx = np.array([pos.get(int(t), -1) for t in tel["tick"]])
    assert (idx >= 0).mean() > 0.99 and np.array_equal(df["truth_present"].to_numpy(), (idx >= 0).astype(np.int8))
    ok = idx >= 0
    for name in ("t", "q", "tip", "contact_force", "penetration", "in_contact"):
        a = truth[name][idx[ok]].astype(np.float64)
        cols = [f"truth_{name}_{k}" for k in range(a.shape[1])] if a.ndim == 2 else [f"truth_{name}"]
        for k, c in enumerate(cols):
            assert np.array_equal(df[c].to_numpy()[ok], a[:, k] if a.ndim == 2 else a), c
        assert np.isnan(df[cols[0]].to_numpy()[~ok]).all()
    # derived columns: the report's error is the table's
    assert np.array_equal(df["fn_err"], (tel["fn_ref"] - tel["fn_ilc"]) - tel["fn"])
    assert np.array_equal(df["t_s"], tel["tick"] / 1000.0)
    fn_true = np.sum(truth["contact_force"] * truth["contact_normal"], axis=1)
    fn_true = np.where(truth["in_contact"] != 0, fn_true, 0.0)
    assert np.array_equal(df["truth_fn"].to_numpy()[ok], fn_true[idx[ok]])
    if fmt == "npz":  # the loader of the logs gives the same frame as the loader of the file
        import pandas as pd
        pd.testing.assert_frame_equal(df, export.session_frame(str(session_dir)), check_exact=True)
    os.remove(path)  # MBs: not kept in pytest's temporary folders


def test_bad_inputs_are_named(session_dir, tmp_path):
    r = run([HIL_RUN, "--export", "xlsx", str(session_dir)])
    assert r.returncode == 2 and "export format 'xlsx': expected one of csv, parquet, npz" in r.stderr
    r = run([HIL_RUN, "hil/scenarios/default.toml", "--export", "csv", str(session_dir)])
    assert r.returncode == 2 and "--export FORMAT DIR writes the table of an existing session folder" in r.stderr
    r = run([HIL_RUN, "--export", "csv", str(tmp_path / "nope")])
    assert r.returncode == 2 and f"{tmp_path / 'nope'}: no such folder" in r.stderr
    r = run([HIL_RUN, "--export", "csv", str(tmp_path)])
    assert r.returncode == 2 and f"{tmp_path / 'telemetry.lcmlog'}: no such file" in r.stderr
    # a file of another column set is refused, naming the difference
    import pandas as pd
    pd.DataFrame({"tick": [1, 2], "fn": [0.0, 1.0]}).to_csv(tmp_path / "other.csv", index=False)
    with pytest.raises(export.ExportError, match=r"other.csv: columns differ .*missing \['utime'"):
        export.load(str(tmp_path / "other.csv"))


def test_parquet_without_pyarrow_says_so(session_dir, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now raises ImportError
    with pytest.raises(export.ExportError, match="format parquet needs the Python package pyarrow.*make deps"):
        export.export(str(session_dir), "parquet", str(tmp_path / "s.parquet"))


def test_docs_export_md_has_the_current_columns():
    with open(os.path.join(ROOT, "docs", "export.md"), encoding="utf-8") as fh:
        doc = fh.read()
    assert export.columns_markdown() in doc, ("docs/export.md's column table is stale: regenerate it with "
                                              "`python -m hil.runner.export --columns-md`")
