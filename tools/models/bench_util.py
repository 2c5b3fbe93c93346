"""Timings, parity errors and match counts of the exported XFeat / LightGlue models (report numbers;
speed is measured here, never in tests).

    python3 tools/models/bench_util.py --models DIR   (DIR from export_xfeat.py / export_lightglue.py)

Prints: XFeat TorchScript ms per 752x480 EuRoC image (torch.set_num_threads(2), median of 10 after
2 warm-ups); LighterGlue ms for 512x512 XFeat keypoints of a real pair with depth/width confidence
off and on (the L3 weights have no confidence heads, so "on" runs the same 3 layers), and the
official superpoint layout (random weights) off/on for the cost of the adaptive checks; parity of
XFeat/LighterGlue with the authors' ONNX graphs (numpy interpreter); match counts and the share
within 2 px of the epipolar line on real V1_01 stereo pairs.
"""
import argparse
import os
import statistics
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lightglue as lg  # noqa: E402
import model_io  # noqa: E402
import onnx_numpy as on  # noqa: E402


def median_ms(fn, reps=10, warmup=2):
    """(median wall ms, median process CPU ms / threads, max wall ms); on a loaded machine the
    CPU time per thread is the better estimate of the uncontended wall time."""
    for _ in range(warmup):
        fn()
    ts, cs = [], []
    for _ in range(reps):
        t, c = time.perf_counter(), time.process_time()
        fn()
        ts.append((time.perf_counter() - t) * 1e3)
        cs.append((time.process_time() - c) * 1e3 / torch.get_num_threads())
    return statistics.median(ts), statistics.median(cs), max(ts)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--models', required=True)
    p.add_argument('--threads', type=int, default=2)
    a = p.parse_args(argv)
    torch.set_num_threads(a.threads)
    xf = torch.jit.load(os.path.join(a.models, 'xfeat.pt')).eval()
    lgm = torch.jit.load(os.path.join(a.models, 'lighterglue-xfeat.pt')).eval()
    left, right, _ = model_io.euroc_pair(0)
    img0, img1 = torch.from_numpy(left)[None, None], torch.from_numpy(right)[None, None]
    size = torch.tensor([752.0, 480.0])
    with torch.no_grad():
        med, lo, hi = median_ms(lambda: xf(img0, 1024, 0.05))
        print('xfeat 752x480 top-1024: median %.1f ms wall (CPU/thread %.1f ms, max %.1f), %d threads' % (med, lo, hi, a.threads))
        k0, _, d0, _ = xf(img0, 512, 0.05)
        k1, _, d1, _ = xf(img1, 512, 0.05)
        for dc, wc in ((-1.0, -1.0), (0.95, 0.99)):
            med, lo, hi = median_ms(lambda: lgm(k0, k1, d0, d1, size, dc, wc, 0.1))
            m, _, layers = lgm(k0, k1, d0, d1, size, dc, wc, 0.1)
            print('lighterglue %dx%d depth/width conf %.2f/%.2f: median %.1f ms wall (CPU/thread %.1f, max %.1f), '
                  '%d matches, %d layers' % (len(k0), len(k1), dc, wc, med, lo, hi, len(m), int(layers)))
        torch.manual_seed(0)
        sp = torch.jit.script(lg.make('superpoint').eval())
        g = torch.Generator().manual_seed(0)
        r0, r1 = torch.rand(512, 2, generator=g) * size, torch.rand(512, 2, generator=g) * size
        e0 = torch.nn.functional.normalize(torch.randn(512, 256, generator=g), dim=1)
        e1 = torch.nn.functional.normalize(torch.randn(512, 256, generator=g), dim=1)
        for dc, wc in ((-1.0, -1.0), (0.95, 0.99)):
            med, lo, hi = median_ms(lambda: sp(r0, r1, e0, e1, size, dc, wc, 0.1), reps=3, warmup=1)
            print('lightglue superpoint-layout (random) 512x512 conf %.2f/%.2f: median %.1f ms wall (CPU/thread %.1f)'
                  % (dc, wc, med, lo))
        # Parity with the authors' LighterGlue graph on these real keypoints.
        m, s, _ = lgm(k0, k1, d0, d1, size, -1.0, -1.0, -1.0)
        ref = on.run_model(model_io.shared_path('models', 'xfeat', 'lighterglue_L3.onnx'),
                           {'kpts0': lg.normalize_keypoints(k0, size)[None].numpy(),
                            'kpts1': lg.normalize_keypoints(k1, size)[None].numpy(),
                            'desc0': d0[None].numpy(), 'desc1': d1[None].numpy()})
        same = ref['matches'].shape == tuple(m.shape) and bool((ref['matches'] == m.numpy()).all())
        print('lighterglue vs ONNX graph: %d mutual matches, identical=%s, max score error %.2e'
              % (len(m), same, np.abs(ref['scores'] - s.numpy()).max() if same else float('nan')))
        for idx in (0, 30, 60, 94):
            l, r, name = model_io.euroc_pair(idx)
            k0, _, d0, _ = xf(torch.from_numpy(l)[None, None], 1024, 0.05)
            k1, _, d1, _ = xf(torch.from_numpy(r)[None, None], 1024, 0.05)
            m, s, _ = lgm(k0, k1, d0, d1, size, 0.95, 0.99, 0.1)
            err = model_io.stereo_epipolar_error(k0[m[:, 0]].numpy(), k1[m[:, 1]].numpy())
            sim = d0 @ d1.t()
            a, b = sim.argmax(1), sim.argmax(0)
            i0 = torch.nonzero(b[a] == torch.arange(len(a)))[:, 0]
            enn = model_io.stereo_epipolar_error(k0[i0].numpy(), k1[a[i0]].numpy())
            print('stereo pair %d (%s): %d/%d kpts; lighterglue (th 0.1) %d matches, %.1f%% < 1 px, %.1f%% < 2 px '
                  'of the epipolar line, median %.2f px; mutual NN %d matches, %.1f%% < 1 px, %.1f%% < 2 px'
                  % (idx, name, len(k0), len(k1), len(m), 100 * (err < 1).mean(), 100 * (err < 2).mean(),
                     np.median(err), len(i0), 100 * (enn < 1).mean(), 100 * (enn < 2).mean()))
    return 0


if __name__ == '__main__':
    sys.exit(main())
