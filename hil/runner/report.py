"""report.json (fixed shape: report.schema.json, docs/report.md), report.md and JUnit XML."""
from __future__ import annotations

import datetime
import json
import math
import os
import re
import xml.etree.ElementTree as ET

SCHEMA_PATH = os.path.join(os.path.dirname(__file__), "report.schema.json")
SCHEMA_ID = "scara-fc/hil-report/1"


def load_schema() -> dict:
    with open(SCHEMA_PATH, encoding="utf-8") as fh:
        return json.load(fh)


_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}


def _is_type(v, t: str) -> bool:
    if t == "integer":
        return isinstance(v, int) and not isinstance(v, bool)
    if t == "number":
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    return isinstance(v, _TYPES[t])


def validate(doc, schema: dict | None = None, where: str = "report") -> list[str]:
    """Errors of doc against the JSON-Schema subset used by report.schema.json
    (type, enum, required, properties, additionalProperties, items, minimum, pattern)."""
    schema = load_schema() if schema is None else schema
    errs: list[str] = []
    t = schema.get("type")
    if t is not None:
        ts = t if isinstance(t, list) else [t]
        if not any(_is_type(doc, x) for x in ts):
            return [f"{where}: {json.dumps(doc)[:60]} is not of type {' or '.join(ts)}"]
    if "enum" in schema and doc not in schema["enum"]:
        errs.append(f"{where}: {json.dumps(doc)[:60]} is not one of {schema['enum']}")
    if "minimum" in schema and _is_type(doc, "number") and doc < schema["minimum"]:
        errs.append(f"{where}: {doc} is below the minimum {schema['minimum']}")
    if "pattern" in schema and isinstance(doc, str) and not re.search(schema["pattern"], doc):
        errs.append(f"{where}: {doc!r} does not match {schema['pattern']}")
    if isinstance(doc, dict):
        for k in schema.get("required", []):
            if k not in doc:
                errs.append(f"{where}: missing key {k!r}")
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties", True)
        for k, v in doc.items():
            if k in props:
                errs += validate(v, props[k], f"{where}.{k}")
            elif extra is False:
                errs.append(f"{where}: unexpected key {k!r}")
            elif isinstance(extra, dict):
                errs += validate(v, extra, f"{where}.{k}")
    if isinstance(doc, list) and "items" in schema:
        for i, v in enumerate(doc):
            errs += validate(v, schema["items"], f"{where}[{i}]")
    return errs


def _clean(v):
    """NaN/inf -> None (JSON has no NaN), numpy scalars -> Python."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def build(*, scenario, rows, summary, checks, failure, totals, sim_time_s, wall_time_s, processes,
          files, git_commit) -> dict:
    doc = {
        "schema": SCHEMA_ID,
        "scenario": scenario.to_dict(),
        "transport": scenario.transport,
        "timing": scenario.timing["mode"],
        "seed": scenario.seed,
        "passed": bool(checks) and all(c["passed"] for c in checks),
        "failure": failure,
        "checks": checks,
        "repetitions": rows,
        "summary": summary,
        "sim_time_s": sim_time_s,
        "wall_time_s": wall_time_s,
        "speed": (sim_time_s / wall_time_s) if wall_time_s > 0 else None,
        "telemetry": {"ticks": totals["ticks"], "gaps": totals["telemetry_gaps"],
                      "frames_lost": totals["frames_lost"], "crc_errors": totals["crc_errors"],
                      "stale_frames": totals["stale_frames"], "alive_errors": totals["alive_errors"],
                      "deadline_misses": totals["deadline_misses"],
                      "content_hash": totals.get("content_hash"),
                      "truncated_logs": totals.get("truncated_logs", []),
                      "log_bytes": totals.get("log_bytes", {}),
                      # lockstep: the candump's stamps are this + tick k ms (docs/bus.md "Logs")
                      "candump_time_base_us": totals.get("candump_time_base_us")},
        "ilc_table": totals.get("ilc_table"),
        "realtime": totals.get("realtime"),  # None in lockstep (hil/runner/realtime.py)
        "pil": totals.get("pil"),  # processor-in-the-loop figures (docs/pil.md), else None
        "processes": processes,
        "files": files,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "git_commit": git_commit,
    }
    return _clean(doc)


def write_json(doc: dict, path: str) -> None:
    errs = validate(doc)
    if errs:
        raise ValueError("report.json does not match report.schema.json:\n  " + "\n  ".join(errs))
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=2, sort_keys=False, allow_nan=False)
        fh.write("\n")
    os.replace(tmp, path)


def _f(v, scale=1.0, fmt="{:.3f}"):
    return "—" if v is None else fmt.format(v * scale)


def truncated_lines(doc: dict) -> list[str]:
    """One line per log whose last event was cut short (a process ended while writing it): the
    report rests on the events before it, and says so (issue 18 point 7)."""
    return [f"**Log cut short**: `{f}`: its last event was cut (a process ended while writing it); the figures "
            f"use the {doc['telemetry']['ticks']} complete ticks before it" if f == "telemetry.lcmlog" else
            f"**Log cut short**: `{f}`: its last event was cut (a process ended while writing it) and is left out"
            for f in (doc.get("telemetry") or {}).get("truncated_logs") or []]


def markdown(doc: dict) -> str:
    sc = doc["scenario"]
    wp = sc["workpiece"]
    wpname = wp.get("name") or (f"outline {wp['outline']['kind']}" if wp.get("outline") else
                                os.path.basename(wp.get("mjcf") or "?"))
    ilc = sc["ilc"]
    lines = [f"# HIL session `{sc['name']}` — {'PASSED' if doc['passed'] else 'FAILED'}", ""]
    if sc["description"]:
        lines += [sc["description"], ""]
    lam = ilc.get("memory")
    lines += [
        "| | |", "|---|---|",
        f"| scenario file | `{sc['path']}` |",
        f"| workpiece | {wpname} |",
        f"| controller | {sc['controller']['mode']} |",
        f"| set-points | {sc['task']['force_n']:g} N, {sc['task']['velocity_mm_s']:g} mm/s |",
        f"| ILC | {'on, g = %g, λ = %s' % (ilc['gain'], 'firmware default' if lam is None else '%g' % lam) if ilc['enabled'] else 'off'} |",
        f"| transport | `{doc['transport']}` |",
        f"| timing | {doc['timing']} |",
        f"| seed | {doc['seed']} |",
        f"| simulated / wall time | {doc['sim_time_s']:.2f} s / {doc['wall_time_s']:.2f} s"
        f" ({_f(doc['speed'], fmt='{:.1f}')}× real time) |",
        f"| telemetry | {doc['telemetry']['ticks']} ticks, {doc['telemetry']['gaps']} gaps |",
        f"| git commit | `{doc['git_commit']}` |", ""]
    if doc["failure"]:
        lines += [f"**Session failed** ({doc['failure']['process'] or 'runner'}): {doc['failure']['reason']}", ""]
    for msg in (doc.get("ilc_table") or {}).get("refused", []):
        lines += [f"**The requested starting ILC table was refused** (learning started from zero): {msg}", ""]
    for f in truncated_lines(doc):
        lines += [f, ""]
    lines += ["## Repetitions", "",
              "RMS of the normal-force error over the tracking phase, raw and after 2nd-order "
              "Butterworth low-/high-pass filters at 0.25 Hz (causal; see docs/report.md).", "",
              "| rep | rms fn [N] | LP [N] | HP [N] | rms vt [mm/s] | peak fn [N] | sensor floor [N] | ILC corr. rms [N] | track [s] | faults | lost | CRC | stale | alive | deadline |",
              "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|"]
    for r in doc["repetitions"]:
        lines.append(f"| {r['index']} | {_f(r['rms_fn'])} | {_f(r['rms_fn_lp'])} | {_f(r['rms_fn_hp'])} | "
                     f"{_f(r['rms_vt'], 1000.0, '{:.2f}')} | {_f(r['peak_fn'], fmt='{:.2f}')} | "
                     f"{_f(r['rms_fn_sensor'])} | {_f(r['ilc_correction_rms'])} | {r['track_time_s']:.2f} | "
                     f"{', '.join(map(str, r['faults'])) or '—'} | {r['frames_lost']} | {r['crc_errors']} | "
                     f"{r['stale_frames']} | {r['alive_errors']} | {r['deadline_misses']} |")
    s = doc["summary"]
    if s.get("repetitions_complete"):
        lines += ["", f"Last / first repetition: raw {_f(s['rms_fn_ratio'])}, LP {_f(s['rms_fn_lp_ratio'])}, "
                      f"HP {_f(s['rms_fn_hp_ratio'])}, tangential velocity {_f(s['rms_vt_ratio'])}."]
    from . import realtime
    lines += realtime.markdown(doc.get("realtime"))
    lines += pil_markdown(doc.get("pil"))
    lines += ["", "## Checks", "", "| check | value | limit | result |", "|---|---|---|---|"]
    for c in doc["checks"]:
        v = c["value"]
        v = f"{v:.4g}" if isinstance(v, float) else v
        lines.append(f"| {c['what']} (`{c['name']}`) | {v} | {c['limit']} | {'pass' if c['passed'] else '**FAIL**'} |")
    lines += ["", "## Files", ""]
    for k, v in doc["files"].items():
        lines.append(f"- {k}: `{v}`")
    return "\n".join(lines) + "\n"


def pil_markdown(p: dict | None) -> list[str]:
    """The processor-in-the-loop section (docs/pil.md): Cortex-M4 instructions per ctl_step."""
    if not p:
        return []
    lines = ["", "## Processor-in-the-loop (Cortex-M4 in QEMU)", "",
             f"{p['steps']} steps on the target, {p['simulated_s']:.1f} s simulated in {p['wall_s']:.1f} s wall "
             f"({p['real_time_factor']:.3f}x real time); instructions per ctl_step counted by SysTick under "
             f"-icount shift=0 ({p['instructions_per_count']} per count).", "",
             "| ticks | steps | worst | tick of the worst | p99 | median | mean |", "|---|---|---|---|---|---|---|"]
    for k, r in p.get("instructions", {}).items():
        lines.append(f"| {k} | {r['steps']} | {r['worst']} | {r['worst_tick']} | {r['p99']} | {r['median']} | "
                     f"{r['mean']:.0f} |")
    return lines


def junit(doc: dict) -> bytes:
    """One <testsuite> per session, one <testcase> per check."""
    name = doc["scenario"]["name"]
    suite = ET.Element("testsuite", name=f"hil.{name}", tests=str(len(doc["checks"])),
                       failures=str(sum(not c["passed"] for c in doc["checks"])), errors="0",
                       time=f"{doc['wall_time_s']:.3f}")
    for c in doc["checks"]:
        tc = ET.SubElement(suite, "testcase", classname=f"hil.{name}", name=c["name"], time="0")
        if not c["passed"]:
            f = ET.SubElement(tc, "failure", message=f"{c['what']}: {c['value']} (limit {c['limit']})")
            f.text = json.dumps(c)
    root = ET.Element("testsuites")
    root.append(suite)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


# ---- report.html: report.md's tables with the plots, for a browser --------------------------
# Made from report.md itself (its headings, tables, paragraphs and lists), so the two cannot
# disagree; the plots (report.json files.plot_*) go in a "Plots" section after the settings.

PLOT_CAPTIONS = {
    "plot_force": "Measured normal force over the set-point (dashed), first and last repetition; the plant's "
                  "true force thin and behind, the ILC's commanded set-point when it differs.",
    "plot_error": "The normal-force error (nominal set-point − measured), raw and low-passed at 0.25 Hz, on a "
                  "zoomed symmetric axis; transients beyond it are clipped and counted.",
    "plot_velocity": "Tangential velocity vs its set-point.",
    "plot_path": "The probe path on the part, its outline drawn; the last repetition coloured by its force error.",
    "plot_rms": "RMS normal-force error per repetition: raw, low-pass and high-pass at 0.25 Hz, with the sensor "
                "noise floor.",
    "plot_ilc": "The ILC correction the table returned along the path in the last repetition, on the paper's "
                "(q2, θr) grid; colour scale ±98th percentile.",
}
PLOT_ORDER = ("plot_force", "plot_error", "plot_velocity", "plot_path", "plot_rms", "plot_ilc")

_CSS = """body{font-family:system-ui,sans-serif;max-width:1500px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0;font-size:.85em}th,td{border:1px solid #ccc;padding:2px 6px}
th{background:#f2f2f2}td.r{text-align:right}code{background:#f4f4f4;padding:0 2px}
h1.pass{color:#176b2c}h1.fail{color:#a11}figure{margin:.5em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.85em;color:#444}
.plots{display:grid;grid-template-columns:repeat(auto-fit,minmax(540px,1fr));gap:.3em 1em}"""


def _inline(text: str) -> str:
    import html as _h
    out = _h.escape(text, quote=False)
    out = re.sub(r"`([^`]*)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", out)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def markdown_to_html(md: str) -> str:
    """The subset of Markdown report.md uses: # / ## headings, pipe tables, - lists, paragraphs."""
    out: list[str] = []
    lines = md.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i]
        if ln.startswith("## "):
            out.append(f"<h2>{_inline(ln[3:])}</h2>")
        elif ln.startswith("# "):
            cls = "pass" if ln.rstrip().endswith("PASSED") else "fail"
            out.append(f'<h1 class="{cls}">{_inline(ln[2:])}</h1>')
        elif ln.startswith("|"):
            block = []
            while i < len(lines) and lines[i].startswith("|"):
                block.append(lines[i])
                i += 1
            head, align = _cells(block[0]), _cells(block[1]) if len(block) > 1 else []
            right = [a.endswith(":") for a in align]
            # a header of empty cells (report.md's key/value tables) is not shown
            rows = ["<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr>"] if any(head) else []
            for b in block[2:]:
                rows.append("<tr>" + "".join(
                    f'<td{" class=r" if k < len(right) and right[k] else ""}>{_inline(c)}</td>'
                    for k, c in enumerate(_cells(b))) + "</tr>")
            out.append("<table>" + "".join(rows) + "</table>")
            continue
        elif ln.startswith("- "):
            items = []
            while i < len(lines) and lines[i].startswith("- "):
                items.append(f"<li>{_inline(lines[i][2:])}</li>")
                i += 1
            out.append("<ul>" + "".join(items) + "</ul>")
            continue
        elif ln.strip():
            out.append(f"<p>{_inline(ln)}</p>")
        i += 1
    return "\n".join(out)


def html(doc: dict) -> str:
    """report.html: report.md's content, the plots (doc['files'] plot_*) after the settings table,
    and links to the session's files.  Images by relative name: the page works in its folder."""
    import html as _h
    body = markdown_to_html(markdown(doc))
    plots = [k for k in PLOT_ORDER if k in doc["files"]]
    figs = "".join(
        f'<figure id="{k}"><img src="{_h.escape(doc["files"][k])}" alt="{_h.escape(PLOT_CAPTIONS[k])}">'
        f"<figcaption>{_h.escape(PLOT_CAPTIONS[k])}</figcaption></figure>" for k in plots)
    section = ('<h2>Plots</h2><div class="plots">' + figs + "</div>") if plots else \
        "<h2>Plots</h2><p>No plots: the session has no complete repetition.</p>"
    body = body.replace("<h2>Repetitions</h2>", section + "\n<h2>Repetitions</h2>", 1)
    # the Files list: each name a link
    body = re.sub(r"<li>([\w ]+): <code>([^<]+)</code></li>",
                  lambda m: f'<li>{m.group(1)}: <a href="{m.group(2)}"><code>{m.group(2)}</code></a></li>', body)
    title = _h.escape(f"HIL session {doc['scenario']['name']} — {'PASSED' if doc['passed'] else 'FAILED'}")
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{title}</title>'
            f"<style>{_CSS}</style></head>\n<body>\n{body}\n</body></html>\n")
