import sys, os, numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))
from hil.runner import ilcfloor, lcmlog, telemetry, metrics
def load(d):
    ev = lcmlog.read(os.path.join(d, 'telemetry.lcmlog'))
    ev = [e for e in ev if e.channel == telemetry.TELEMETRY_CHANNEL]
    return telemetry._type('telemetry_t').decode([e.data for e in ev], telemetry.TELEMETRY_CHANNEL)
def reps(a):
    out = {}
    for r in sorted(set(a['rep'].tolist())):
        m = (a['rep'] == r) & (a['phase'] == 2)
        idx = np.flatnonzero(m)
        if len(idx): out[r] = idx
    return out
if __name__ == '__main__':
    d = sys.argv[1]
    a = load(d)
    R = reps(a)
    fnom = a['fn_ref'] - a['fn_ilc']
    bl, al = metrics.butter2(0.25, 1000, 'low'); bh, ah = metrics.butter2(0.25, 1000, 'high')
    prev = None
    for r, idx in R.items():
        e = fnom[idx] - a['fn'][idx]
        ev = a['vt_ref'][idx] - a['vt'][idx]
        lp = metrics.filt(bl, al, e); hp = metrics.filt(bh, ah, e)
        # spectrum
        E = np.abs(np.fft.rfft(e - e.mean()))**2; f = np.fft.rfftfreq(len(e), 1e-3)
        tot = E.sum()
        bands = [(0, .25), (.25, 1), (1, 3), (3, 10), (10, 30), (30, 100), (100, 500)]
        bp = ' '.join('%g-%g:%.0f%%' % (lo, hi, 100 * E[(f >= lo) & (f < hi)].sum() / tot) for lo, hi in bands)
        pk = f[np.argmax(E * (f > 0.5))]
        print(f"rep {r}: n={len(idx)} rms {metrics.rms(e):.3f} lp {metrics.rms(lp):.3f} hp {metrics.rms(hp):.3f} mean {e.mean():.3f} vt {metrics.rms(ev)*1e3:.2f}mm/s ilc rms {metrics.rms(a['fn_ilc'][idx]):.3f} peak f {pk:.2f}Hz")
        print('   ', bp)
        print(f"    q2 start {np.degrees(a['q'][idx[0],1]):.3f} thr start {np.degrees(a['theta_r'][idx[0]]):.2f} x0 {a['x'][idx[0]]*1e3:.2f} y0 {a['y'][idx[0]]*1e3:.2f}")

def repeatability(a, R, cut=(0.25, 1, 3, 10, 1000)):
    """Resample each rep's error on the path position (nearest point of the previous rep's path), correlate."""
    fnom = a['fn_ref'] - a['fn_ilc']
    keys = list(R)
    res = []
    for k0, k1 in zip(keys, keys[1:]):
        i0, i1 = R[k0], R[k1]
        dist, nn = nearest(a['x'][i0], a['y'][i0], a['x'][i1], a['y'][i1])
        row = [k0, k1, np.median(dist) * 1e3]
        for fc in cut:
            e0 = fnom[i0] - a['fn'][i0]; e1 = fnom[i1] - a['fn'][i1]
            if fc < 500:
                b, aa = metrics.butter2(fc, 1000, 'low')
                # zero-phase so position alignment is not skewed
                e0 = filtfilt(b, aa, e0); e1 = filtfilt(b, aa, e1)
            x = e0[nn]; y = e1
            c = np.corrcoef(x, y)[0, 1]
            # repeatable part estimate: the mean of the two; non-repeatable: half the difference
            nr = metrics.rms(y - x) / np.sqrt(2)   # std of the non-repeatable part (independent between reps)
            rr = np.sqrt(max(metrics.rms((x + y) / 2) ** 2 - nr ** 2 / 2, 0.0))  # repeatable part
            row.append((fc, c, metrics.rms(y), rr, nr))
        res.append(row)
    return res


def filtfilt(b, a, x):
    y = metrics.filt(b, a, x)
    return metrics.filt(b, a, y[::-1])[::-1]

nearest = ilcfloor.nearest  # one copy: hil/runner/ilcfloor.py
