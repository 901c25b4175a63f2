import sys; sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__))); import ana, numpy as np
import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt
names=sys.argv[1].split(','); out=sys.argv[2]; rep=int(sys.argv[3]) if len(sys.argv)>3 else 1
fig,ax=plt.subplots(len(names)*2,1,figsize=(16,4*len(names)),sharex=True)
for k,n in enumerate(names):
    a=ana.load(n); R=ana.reps(a); i=R[rep]; t=np.arange(len(i))*1e-3
    ax[2*k].plot(t,a['fn'][i]-20,lw=.5,label=n+' fn-20'); ax[2*k].plot(t,a['fn_ilc'][i],lw=.8,label='ilc'); ax[2*k].set_ylim(-8,8); ax[2*k].legend()
    ax[2*k+1].plot(t,a['qd'][i,0],label='qd1'); ax[2*k+1].plot(t,a['qd'][i,1],label='qd2'); ax[2*k+1].plot(t,a['vt'][i]*3,label='vt*3',lw=.5); ax[2*k+1].set_ylim(-.2,.2); ax[2*k+1].grid(); ax[2*k+1].legend()
plt.tight_layout(); plt.savefig(out,dpi=55)
