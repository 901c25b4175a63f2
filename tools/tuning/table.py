import json, os, sys
R = sys.argv[1] if len(sys.argv) > 1 else '/tmp/tune/runs'
def load(s):
    p = f'{R}/{s}/summary.json'
    return {r['workpiece']: r for r in json.load(open(p))} if os.path.exists(p) else {}
no, lit, de = load('paper-noilc'), load('paper'), load('paper-default')
def reps(s, name):
    p = f'{R}/{s}/{name}/report.json'
    if not os.path.exists(p): return None
    return json.load(open(p))
f = lambda x, n=3: '—' if x is None else (f'{x:.{n}f}' if isinstance(x, float) else str(x))
print('| piece | v [mm/s] | ILC | reps | rms fn rep 1 (raw / LP / HP) [N] | rms fn rep 10 (raw / LP / HP) [N] | ratio raw | ratio LP | rms vt rep 1 → 10 [mm/s] | vt ratio | peak fn, any rep [N] | sensor floor [N] | faults (code) |')
print('|---|---|---|---|---|---|---|---|---|---|---|---|---|')
for w in 'ABCDEF':
    for lab, s, pre, d in (('off', 'paper-noilc', 'noilc', no), ('λ = 1 (paper)', 'paper', 'paper', lit), ('λ = 0.25 (default)', 'paper-default', 'default', de)):
        r = d.get(w)
        if not r: print(f'| {w} | | {lab} | not run | | | | | | | | | |'); continue
        rep = reps(s, f'{pre}-{w}')
        rr = rep['repetitions']; ok = [q for q in rr if q.get('complete') and q['rms_fn'] is not None]; a, b = ok[0], ok[-1]
        faults = sorted({x for q in rr for x in q['faults']})
        print(f"| {w} | {r['v [mm/s]']} | {lab} | {len(ok)}/{len(rr)} (last: {b['index']}) | {a['rms_fn']:.3f} / {a['rms_fn_lp']:.3f} / {a['rms_fn_hp']:.3f} | "
              f"{b['rms_fn']:.3f} / {b['rms_fn_lp']:.3f} / {b['rms_fn_hp']:.3f} | {b['rms_fn']/a['rms_fn']:.3f} | {b['rms_fn_lp']/a['rms_fn_lp']:.3f} | "
              f"{a['rms_vt']*1e3:.2f} → {b['rms_vt']*1e3:.2f} | {b['rms_vt']/a['rms_vt']:.3f} | {max(q['peak_fn'] for q in ok):.1f} | {f(r['sensor floor [N]'])} | {', '.join(map(str, faults)) or '—'} |")
