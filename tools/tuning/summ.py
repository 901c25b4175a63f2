import re, collections
rows = collections.defaultdict(dict); par = {}
for l in open('/tmp/tune/results.txt'):
    m = re.match(r'g(\w\w)([A-F]) \S+ \S+ ilc=0 lam=- (.*?) :: ([\d.]+)/([\d.]+)/([\d.]+) vt([\d.]+) pk([\d.]+)', l)
    if m:
        t, w, p, fn, lp, hp, vt, pk = m.groups()
        rows[t][w] = (float(fn), float(vt), float(pk)); par[t] = p
base = rows['00']
print('tag  ' + ' '.join(f'{w:>11}' for w in 'ABCDEF') + '   Jfn   Jvt   J  params')
for t in sorted(rows):
    r = rows[t]
    if len(r) < 6: 
        print(t, 'incomplete', len(r)); continue
    jf = sum(r[w][0] / base[w][0] for w in r) / 6; jv = sum(r[w][1] / base[w][1] for w in r) / 6
    print(f'{t}   ' + ' '.join(f'{r[w][0]:5.2f}/{r[w][1]:5.2f}' for w in 'ABCDEF') + f'  {jf:.3f} {jv:.3f} {jf+0.25*jv:.3f}  {par[t]}')
