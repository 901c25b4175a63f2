"""run one tuning session: sweep.py NAME WP SPEED REPS ILC(0/1) [LAMBDA|-] k=v ..."""
import sys, os, json, subprocess
name, wp, speed, reps, ilc, lam = sys.argv[1:7]
kv = dict(a.split('=') for a in sys.argv[7:])
d = '/tmp/tune/s/' + name
sc = f'/tmp/tune/scen/{name}.toml'
with open(sc, 'w') as f:
    f.write(f'name = "{name}"\nseed = 1\ntransport = "loopback"\n[workpiece]\nname = "{wp}"\n')
    f.write(f'[task]\nforce_n = 20.0\nvelocity_mm_s = {speed}\nlaps = 1\nrepetitions = {reps}\n')
    f.write(f'[ilc]\nenabled = {"true" if ilc == "1" else "false"}\ngain = 0.5\n')
    if lam != '-':
        f.write(f'memory = {lam}\n')
    f.write('[timing]\nmode = "lockstep"\nhang_timeout_s = 120\n[limits]\nmax_frames_lost = 0\nfaults_allowed = true\n')
    if kv:
        f.write('[controller.params]\n' + ''.join(f'{k} = {v}\n' for k, v in kv.items()))
r = subprocess.run(['nice', '-n', '5', '/work/main/hil/run', sc, '--out', d, '--force', '--no-build', '--build', os.environ.get('TB', 'build-tune'), '--quiet'],
                   cwd='/work/main', capture_output=True, text=True)
for fn in ('bus.candump', 'truth.lcmlog'):
    try: os.remove(os.path.join(d, fn))
    except OSError: pass
try:
    rep = json.load(open(os.path.join(d, 'report.json')))
except Exception:
    print(name, 'FAILED', r.stdout[-500:], r.stderr[-800:]); sys.exit(1)
rows = rep['repetitions']
s = ' | '.join(f"{x['rms_fn']:.3f}/{x['rms_fn_lp']:.3f}/{x['rms_fn_hp']:.3f} vt{x['rms_vt']*1e3:.2f} pk{x['peak_fn']:.1f}{' F' if x['faults'] else ''}" for x in rows)
line = f"{name} {wp} {speed} ilc={ilc} lam={lam} {' '.join(sys.argv[7:])} :: {s}"
print(line)
open('/tmp/tune/results.txt', 'a').write(line + '\n')
