"""Maps a precursor's caught peak state (/event_states, docs/analyses.md): each disk coloured by
its non-affine kinetic energy (log scale, six decades), the disks above the mean in red, the
catalogue's epicentre and radius dashed; the whole box and a zoom of 4 radii.

    python3 docs/event_burst.py RUN.h5 K OUT.png [DPI]     (h5py, numpy, matplotlib)
"""
import h5py, numpy as np, sys, matplotlib
matplotlib.use("Agg"); import matplotlib.pyplot as plt
from matplotlib.collections import EllipseCollection
f=h5py.File(sys.argv[1],'r'); k=int(sys.argv[2]); g=f['event_states/%06d'%k]; P=f['events/precursors']
def load(s): return s['x'][:].reshape(-1,2), s['v'][:].reshape(-1,2), s['r'][:], s['omega'][:]
def na(x,v,m):
    X=x-np.average(x,axis=0,weights=m); V=v-np.average(v,axis=0,weights=m)
    A=(m[:,None]*V).T@X @ np.linalg.pinv((m[:,None]*X).T@X); return V-X@A.T
x0,v0,r,w0=load(g['onset']); x,v,_,w=load(g['peak']); m=np.pi*r*r
u=na(x,v,m); e=0.5*m*(u*u).sum(1)
hot=e>e.mean()
ex,ey,R=P['x_epicentre'][k],P['y_epicentre'][k],P['radius'][k]
fig,axs=plt.subplots(1,2,figsize=(11,5.2))
for ax,zoom in zip(axs,(None,4*R)):
    ec=EllipseCollection(2*r,2*r,np.zeros_like(r),units='x',offsets=x,offset_transform=ax.transData,
                         array=np.log10(e+1e-30),cmap='viridis',clim=(np.log10(e.max())-6,np.log10(e.max())))
    ax.add_collection(ec)
    ax.plot(x[hot,0],x[hot,1],'.',ms=1.5 if zoom is None else 4,color='r')
    th=np.linspace(0,2*np.pi,200); ax.plot(ex+R*np.cos(th),ey+R*np.sin(th),'w--',lw=1)
    if zoom is None: ax.set_xlim(x[:,0].min()-0.01,x[:,0].max()+0.01); ax.set_ylim(x[:,1].min()-0.01,x[:,1].max()+0.01)
    else: ax.set_xlim(ex-zoom,ex+zoom); ax.set_ylim(max(x[:,1].min()-0.01,ey-zoom),ey+zoom)
    ax.set_aspect('equal'); ax.set_xlabel('x'); ax.set_ylabel('y')
fig.colorbar(ec,ax=axs,label='log10 non-affine kinetic energy per disk',shrink=0.8)
fig.suptitle('N = 16384, precursor %d (f/f0 = %.3f): the caught peak state, t = %.4f. Red: the %.1f%% of the disks above the mean,\ncarrying %.0f%% of the non-affine energy; dashed: the catalogue\'s epicentre and radius (%.3f)'%(
    k,P['f_over_f0'][k],g['peak'].attrs['t'],100*hot.mean(),100*e[hot].sum()/e.sum(),R),fontsize=9)
fig.savefig(sys.argv[3],dpi=int(sys.argv[4]) if len(sys.argv) > 4 else 90)
print('hot',hot.mean(),e[hot].sum()/e.sum())
