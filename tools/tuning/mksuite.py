"""mksuite.py OUTDIR 'k=v k=v' : copies of hil/scenarios/{paper-noilc,paper,paper-default} with
[controller.params] added and transport loopback; an optional reps override via REPS env."""
import sys, os, glob, re
out, kv = sys.argv[1], sys.argv[2].split()
reps = os.environ.get('REPS')
for s in ('paper-noilc', 'paper', 'paper-default'):
    os.makedirs(os.path.join(out, s), exist_ok=True)
    for f in sorted(glob.glob(f'/work/main/hil/scenarios/{s}/*.toml')):
        t = open(f).read()
        t = re.sub(r'^transport = .*$', 'transport = "loopback"', t, flags=re.M)
        t = t.replace('hang_timeout_s = 30', 'hang_timeout_s = 120')
        if reps:
            t = re.sub(r'^repetitions = \d+', f'repetitions = {reps}', t, flags=re.M)
        assert '[controller' not in t, f
        if kv:
            t += '\n[controller.params]\n' + ''.join(f'{a.split("=")[0]} = {a.split("=")[1]}\n' for a in kv)
        open(os.path.join(out, s, os.path.basename(f)), 'w').write(t)
print('ok')
