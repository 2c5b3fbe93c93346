"""Exports LightGlue / LighterGlue to TorchScript and ONNX.

    python3 tools/models/export_lightglue.py --out DIR [--layout lighterglue|disk|aliked|superpoint]
        [--weights PATH] [--heads PATH] [--random] [--onnx-threshold 0.1] [--no-onnx]

lighterglue (default): weights from ../shared/models/xfeat/lighterglue_L3.onnx (or --weights),
writes DIR/lighterglue-xfeat.pt/.onnx. The graph has no intermediate confidence heads: with
--heads (the file of train_lighterglue_heads.py) adaptive depth/width are on in the TorchScript
model; without, they are off whatever the confidences passed (layers_used is always 3).
disk/aliked/superpoint: --weights an official cvg/LightGlue .pth (e.g. disk_lightglue.pth),
writes DIR/lightglue-<layout>.pt/.onnx; --random writes lightglue-<layout>-random.pt/.onnx with
seeded random weights (tests only). Exit code 2 with a message when the weights are missing.

TorchScript (torch.jit.script, dynamic N, M, adaptive depth/width kept):
  forward(kpts0 [N,2] px, kpts1 [M,2] px, desc0 [N,D], desc1 [M,D], image_size [2] (w, h),
          depth_confidence, width_confidence, filter_threshold)
    -> (matches [K,2] int64, scores [K], layers_used [] int64)
ONNX (opset 17, dynamic N, M; fixed depth, fixed filter threshold): inputs kpts0, kpts1, desc0,
desc1, image_size; outputs matches, scores. Checked with onnx.checker.
"""
import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lightglue  # noqa: E402
import model_io  # noqa: E402


def build(layout, weights, random, heads=None):
    """(model, file stem) or raises FileNotFoundError."""
    if layout == 'lighterglue':
        path = weights or model_io.shared_path('models', 'xfeat', 'lighterglue_L3.onnx')
        if not os.path.isfile(path):
            raise FileNotFoundError('LighterGlue weights not found: %s (see ../shared/models/xfeat/README.md)' % path)
        if heads is not None and not os.path.isfile(heads):
            raise FileNotFoundError('LighterGlue heads not found: %s (made by train_lighterglue_heads.py)' % heads)
        return lightglue.lighterglue_from_onnx(path, heads), 'lighterglue-xfeat'
    model = lightglue.make(layout)
    if random:
        torch.manual_seed(0)
        model = lightglue.make(layout)
        return model.eval(), 'lightglue-%s-random' % layout
    if not weights or not os.path.isfile(weights):
        raise FileNotFoundError('LightGlue %s weights not found: %r; pass --weights <official %s_lightglue.pth> '
                                '(or --random for tests)' % (layout, weights, layout))
    sd = torch.load(weights, map_location='cpu')
    lightglue.load_state_dict_official(model, sd)
    return model.eval(), 'lightglue-%s' % layout


def export_onnx(model, path, threshold):
    import onnx
    n, m, d = 64, 48, model.input_dim
    g = torch.Generator().manual_seed(0)
    args = (torch.rand(n, 2, generator=g) * 400, torch.rand(m, 2, generator=g) * 400,
            torch.nn.functional.normalize(torch.randn(n, d, generator=g), dim=1),
            torch.nn.functional.normalize(torch.randn(m, d, generator=g), dim=1),
            torch.tensor([640.0, 480.0]))
    with torch.no_grad():
        torch.onnx.export(lightglue.LightGlueOnnx(model, threshold), args, path,
                          input_names=['kpts0', 'kpts1', 'desc0', 'desc1', 'image_size'],
                          output_names=['matches', 'scores'],
                          dynamic_axes={'kpts0': {0: 'n0'}, 'kpts1': {0: 'n1'}, 'desc0': {0: 'n0'},
                                        'desc1': {0: 'n1'}, 'matches': {0: 'k'}, 'scores': {0: 'k'}},
                          opset_version=17)
    onnx.checker.check_model(onnx.load(path))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', required=True)
    p.add_argument('--layout', default='lighterglue', choices=sorted(lightglue.LAYOUTS))
    p.add_argument('--weights', default=None)
    p.add_argument('--random', action='store_true', help='seeded random weights (tests only)')
    p.add_argument('--heads', default=None, help='lighterglue: adaptive heads (train_lighterglue_heads.py)')
    p.add_argument('--onnx-threshold', type=float, default=0.1)
    p.add_argument('--no-onnx', action='store_true')
    a = p.parse_args(argv)
    try:
        model, stem = build(a.layout, a.weights, a.random, a.heads)
    except FileNotFoundError as e:
        print('export_lightglue: %s' % e, file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    pt = os.path.join(a.out, stem + '.pt')
    torch.jit.script(model).save(pt)
    print('wrote', pt)
    if not a.no_onnx:
        path = os.path.join(a.out, stem + '.onnx')
        export_onnx(model, path, a.onnx_threshold)
        print('wrote', path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
