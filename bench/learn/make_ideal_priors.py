# Usage: /usr/bin/python3 bench/learn/make_ideal_priors.py SCENE [K]
# Writes SCENE/1_single_view_prediction/ideal/: the ground truth (train/{BaseCol,Roughness,Metallic})
# quantised to 8 bit, K identical candidates per view: the ceiling study of docs/fusion-training.md.
# Ideal candidates: ground truth quantised to 8 bit (as PriorSimOptions::none()), K copies.
import os, sys, numpy as np, OpenImageIO as oiio
scene = sys.argv[1]; K = int(sys.argv[2]) if len(sys.argv) > 2 else 16
out = os.path.join(scene, "1_single_view_prediction", "ideal")
def read(p):
    b = oiio.ImageBuf(p); return b.get_pixels(oiio.FLOAT)
def q8(a): return np.clip(np.floor(np.clip(a, 0, 1) * 255 + 0.5), 0, 255).astype(np.uint8)
def write(p, a):
    spec = oiio.ImageSpec(a.shape[1], a.shape[0], a.shape[2], oiio.UINT8)
    o = oiio.ImageOutput.create(p); o.open(p, spec); o.write_image(a); o.close()
for g, src, ch in [("albedo", "BaseCol", 3), ("roughness", "Roughness", 1), ("metallic", "Metallic", 1)]:
    os.makedirs(os.path.join(out, g), exist_ok=True)
    d = os.path.join(scene, "train", src)
    for f in sorted(os.listdir(d)):
        if not f.endswith(".exr"): continue
        a = q8(read(os.path.join(d, f))[:, :, :ch])
        for k in range(K): write(os.path.join(out, g, f[:-4] + "_%03d.png" % k), a)
print("done", out)
