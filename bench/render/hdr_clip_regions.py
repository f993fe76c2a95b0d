#!/usr/bin/python3
"""Where the re-render's rgb_hdr converges slowly: the plain squared error of clip(e L, 0, 1) at
8 bits against the truth's, per view and per region of the true value t, for re-renders at
several spp (docs/benchmarks.md, "Where rgb_hdr's drift lives").

    iif run graphs/iif.json --set scene=SCENE --set render_eval.spp=N --output renders --out OUT_N
    /usr/bin/python3 bench/render/hdr_clip_regions.py SCENE 64=OUT_64 128=OUT_128 256=OUT_256

Under 1/spp convergence (what the debiased metric removes) each doubling's step is half the
previous one: the last column is 0.5. Needs python3-openimageio and python3-numpy.
"""
import json
import sys

import numpy as np
import OpenImageIO as oiio


def read(path):
    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)[..., :3]


def quantised(x):
    return np.round(np.clip(x, 0, 1) * 255) / 255


def main():
    scene, runs = sys.argv[1], dict(a.split('=', 1) for a in sys.argv[2:])
    spps = sorted(runs, key=int)
    frames = json.load(open(f'{scene}/train/transforms.json'))['frames']
    names = sorted(n[:-4] for n in __import__('os').listdir(f'{runs[spps[0]]}/rerender') if n.endswith('.exr'))
    print('| view | region (share) | plain MSE at ' + ' / '.join(spps) + ' spp | last step / previous |')
    print('|---|---|---|---|')
    for name in names:
        e = frames[int(name.split('_')[0])].get('exposure', 1.0)
        t = read(f'{scene}/train/ImageHDR/{name}.exr') * e
        regions = {'t >= 0.98': t >= 0.98, '0.5 <= t < 0.98': (t >= 0.5) & (t < 0.98), 't < 0.5': t < 0.5}
        preds = [quantised(read(f'{runs[s]}/rerender/{name}.exr') * e) for s in spps]
        for label, mask in regions.items():
            mse = [float(((p - quantised(t))[mask] ** 2).sum() / t.size) for p in preds]
            steps = [a - b for a, b in zip(mse, mse[1:])]
            ratio = steps[-1] / steps[-2] if len(steps) >= 2 and steps[-2] != 0 else float('nan')
            print(f'| {name} | {label} ({100 * mask.mean():.1f} %) | ' + ' / '.join(f'{m:.3e}' for m in mse) +
                  f' | {ratio:.2f} |')


if __name__ == '__main__':
    main()
