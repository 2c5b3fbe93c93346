"""Exports XFeat (weights from the ONNX graph in ../shared/models/xfeat) to TorchScript and ONNX.

    python3 tools/models/export_xfeat.py --out DIR [--weights xfeat_1024_640x360.onnx]
        [--onnx-size 480x752] [--onnx-top-k 1024] [--onnx-threshold 0.05]

DIR/xfeat.pt (torch.jit.script: any H, W; forward(image [1,1,H,W], top_k, score_threshold) ->
(keypoints [N,2], scores [N], descriptors [N,64], score_map [1,1,H,W])) and DIR/xfeat.onnx
(input 'image' [1,1,H,W] of the fixed --onnx-size, fixed top-k and threshold; checked with
onnx.checker). Exit code 2 when the weights are missing.
"""
import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import model_io  # noqa: E402
import xfeat  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', required=True)
    p.add_argument('--weights', default=model_io.shared_path('models', 'xfeat', 'xfeat_1024_640x360.onnx'))
    p.add_argument('--onnx-size', default='480x752', help='HxW of the ONNX input')
    p.add_argument('--onnx-top-k', type=int, default=1024)
    p.add_argument('--onnx-threshold', type=float, default=0.05)
    p.add_argument('--no-onnx', action='store_true')
    a = p.parse_args(argv)
    if not os.path.isfile(a.weights):
        print('export_xfeat: weights not found: %s (see ../shared/models/xfeat/README.md)' % a.weights,
              file=sys.stderr)
        return 2
    try:
        h, w = (int(v) for v in a.onnx_size.lower().split('x'))
    except ValueError:
        print('export_xfeat: --onnx-size must be HxW, got %r' % a.onnx_size, file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    model = xfeat.xfeat_from_onnx(a.weights)
    scripted = torch.jit.script(model)
    pt = os.path.join(a.out, 'xfeat.pt')
    scripted.save(pt)
    print('wrote', pt)
    if not a.no_onnx:
        import onnx
        path = os.path.join(a.out, 'xfeat.onnx')
        dummy = torch.rand(1, 1, h, w)
        with torch.no_grad():
            torch.onnx.export(xfeat.XFeatOnnx(model, a.onnx_top_k, a.onnx_threshold), (dummy,), path,
                              input_names=['image'],
                              output_names=['keypoints', 'scores', 'descriptors', 'score_map'],
                              dynamic_axes={'keypoints': {0: 'n'}, 'scores': {0: 'n'}, 'descriptors': {0: 'n'}},
                              opset_version=16)
        onnx.checker.check_model(onnx.load(path))
        print('wrote', path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
