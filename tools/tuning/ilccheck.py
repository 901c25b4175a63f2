import sys; sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__))); import ana, numpy as np
from hil.runner import metrics
d=sys.argv[1]; lam=float(sys.argv[2]) if len(sys.argv)>2 else 0.25
a=ana.load(d); R=ana.reps(a); ks=list(R)
fnom=a['fn_ref']-a['fn_ilc']; e=fnom-a['fn']
b,aa=metrics.butter2(3,1000,'low')
for k0,k1 in zip(ks,ks[1:]):
    i0,i1=R[k0],R[k1]
    dist,nn=ana.nearest(a['x'][i0],a['y'][i0],a['x'][i1],a['y'][i1])
    # expected change of correction: u_{k+1}(p) - u_k(p) ~ g * e_k(p)  (lambda=0 exact, otherwise averaged)
    du = a['fn_ilc'][i1] - a['fn_ilc'][i0][nn]
    ek = ana.filtfilt(b,aa,e[i0])[nn]
    ok = a['fn'][i1] > 5
    c = np.corrcoef(du[ok], ek[ok])[0,1]
    slope = np.polyfit(ek[ok], du[ok], 1)[0]
    # learned when? gate
    print(f"rep {k0}->{k1}: median path offset {np.median(dist)*1e3:.3f} mm; corr(du_{k1}, e_{k0} LP3Hz) {c:.2f}, slope {slope:.3f} (g=0.5 λ={lam});"
          f" rms u {metrics.rms(a['fn_ilc'][i1]):.3f}; start dist to prev start {np.hypot(a['x'][i1[0]]-a['x'][i0[0]],a['y'][i1[0]]-a['y'][i0[0]])*1e3:.2f} mm")
