"""Independent check of the encounter model's release rule (src/timestep/encounter.rs) for a
reversible well, written apart from the engine: many independent pairs (relative coordinate in a
periodic box), free Gaussian steps of rms sigma per axis, every step ending inside the edge sphere
captured (P = 1), bonded pairs released with p_off = M / Z_b and put back at |y + xi| (y uniform in
the ball near its edge, xi a step) when outside ("exact") or at a flat-edge distance ("flat").
Prints the time-averaged bound fraction against Z_b / (Z_b + V_free).

    python3 tools/reversible_well_check.py SEED exact|flat PAIRS STEPS

The case is validation::wells' 5 kT pair case at the default step (a = 0.1 um, h_c = 4 nm,
sigma = 14 nm, 2 spheres at 1.5 %). Measured 17 Dec 2026: exact 0.994, flat 1.013
(10 000 pairs, 8000 steps, second half averaged).
"""
import numpy as np, sys
from scipy.special import erfc
rng=np.random.default_rng(int(sys.argv[1]) if len(sys.argv)>1 else 1)
a=0.1e-6; hc=4e-9; U0=5.0; R=2*a+hc; contact=2*a
L=(2*4.18879e-21/0.015)**(1/3)  # box as the case: 2 spheres at 1.5 %
sigma=14.0e-9
placement=sys.argv[2] if len(sys.argv)>2 else 'exact'
# Z_b
h=np.linspace(0,hc,20001); f=4*np.pi*(contact+h)**2*np.exp(U0*(1-h/hc)); Zb=np.trapezoid(f,h)
# leak M exact (MC-free: numeric)
rho=np.linspace(max(R-10*sigma,0),R,801); th=np.linspace(0,np.pi,801)
RR,TT=np.meshgrid(rho,th,indexing='ij')
t=np.sqrt(np.maximum(R*R-RR**2*np.sin(TT)**2,0))-RR*np.cos(TT); x=t/sigma
S=erfc(x/np.sqrt(2))+np.sqrt(2/np.pi)*x*np.exp(-x*x/2)
esc=np.trapezoid(S*0.5*np.sin(TT),th,axis=1); M=np.trapezoid(4*np.pi*rho**2*esc,rho)
print("M/flat", M/(4*np.pi*R*R*sigma/np.sqrt(2*np.pi)))
poff=M/Zb
V=L**3; expected=Zb/(Zb+V-4/3*np.pi*R**3)
n=int(sys.argv[3]); steps=int(sys.argv[4])
pos=rng.uniform(-L/2,L/2,(n,3)); r=np.linalg.norm(pos,axis=1)
while (r<R).any():
    k=r<R; pos[k]=rng.uniform(-L/2,L/2,(k.sum(),3)); r=np.linalg.norm(pos,axis=1)
bound=np.zeros(n,bool)
def release(k):
    out=np.empty((k,3))
    todo=np.arange(k)
    while len(todo):
        m=len(todo)
        if placement=='exact':
            inner=R-10*sigma
            u=rng.uniform(size=m); rr=(inner**3+u*(R**3-inner**3))**(1/3)
            y=np.zeros((m,3)); y[:,0]=rr
            e=y+sigma*rng.standard_normal((m,3))
            d=np.linalg.norm(e,axis=1)
        else:
            s=sigma*(rng.standard_normal(m)-8*rng.uniform(size=m)); d=R+s
        ok=d>R
        # random direction
        v=rng.standard_normal((ok.sum(),3)); v/=np.linalg.norm(v,axis=1)[:,None]
        out[todo[ok]]=v*d[ok][:,None]
        todo=todo[~ok]
    return out
acc=0.0
for st in range(steps):
    free=~bound
    new=pos[free]+sigma*rng.standard_normal((free.sum(),3))
    new=(new+L/2)%L-L/2
    cap=np.linalg.norm(new,axis=1)<R
    idx=np.where(free)[0]
    pos[idx]=new
    bound[idx[cap]]=True
    # releases (bound at step start only)
    b0=np.where(bound)[0]; b0=b0[~np.isin(b0,idx[cap])]
    rel=b0[rng.uniform(size=len(b0))<poff]
    if len(rel): pos[rel]=release(len(rel)); bound[rel]=False
    if st>=steps//2: acc+=bound.mean()
print(placement, "bound", acc/(steps-steps//2), "expected", expected, "ratio", acc/(steps-steps//2)/expected, "poff", poff)
