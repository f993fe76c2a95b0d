# Usage: /usr/bin/python3 bench/learn/albedo_error_split.py OUT SCENE
# OUT = an `iif run graphs/fusion.json --out OUT` folder (maps/albedo/*.exr), SCENE its scene.
# Splits the squared albedo error (raw, no affine) into object-boundary pixels (a 3x3 neighbour
# has another object id) and interiors, and lists the objects with the largest share.
import os, sys, numpy as np, OpenImageIO as oiio
run=sys.argv[1]; d=os.path.join(sys.argv[2], "train")
def read(p): return oiio.ImageBuf(p).get_pixels(oiio.FLOAT)
tot=[];bnd=[];inn=[];nb=0;nn=0; per={}
for f in sorted(os.listdir(d+"/BaseCol")):
    n=f[:-4]
    gt=np.clip(read(d+"/BaseCol/"+f)[:,:,:3],0,1)
    pr=np.clip(read(run+"/maps/albedo/"+n+".exr")[:,:,:3],0,1)
    ids=read(d+"/IndexMA/"+f)[:,:,0]
    p=np.pad(ids,1,mode='edge')
    edge=np.zeros(ids.shape,bool)
    for dy in range(3):
        for dx in range(3): edge|= p[dy:dy+ids.shape[0],dx:dx+ids.shape[1]]!=ids
    e=((gt-pr)**2).mean(-1)
    tot.append(e.mean()); bnd.append(e[edge].sum()); inn.append(e[~edge].sum()); nb+=edge.sum(); nn+=(~edge).sum()
    for o in np.unique(ids):
        m=ids==o; per.setdefault(int(o),[0,0]); per[int(o)][0]+=e[m].sum(); per[int(o)][1]+=m.sum()
N=nb+nn
print("raw psnr %.2f"%(10*np.log10(1/np.mean(tot))))
print("edge px frac %.3f, share of SSE: edge %.3f interior %.3f"%(nb/N, sum(bnd)/(sum(bnd)+sum(inn)), sum(inn)/(sum(bnd)+sum(inn))))
print("psnr if edges perfect %.2f, if interior perfect %.2f"%(10*np.log10(N/sum(inn)),10*np.log10(N/sum(bnd))))
tops=sorted(per.items(), key=lambda kv:-kv[1][0])[:8]
S=sum(v[0] for v in per.values())
for o,(s,c) in tops: print("obj",o,"share %.3f px %d mse %.5f"%(s/S,c,s/c))
