#!/usr/bin/python3
"""Exports DISK to TorchScript and ONNX.

  /usr/bin/python3 tools/models/export_disk.py --out DIR [--weights depth-save.pth] [--random]
      [--onnx-size 752x480] [--onnx-top-k 1000]

With --weights (the official cvlab-epfl/disk checkpoint, state dict under 'extractor'):
DIR/disk.pt and DIR/disk.onnx. With --random (tests only: seeded random weights):
DIR/disk-random.pt and DIR/disk-random.onnx. TorchScript contract: forward(image [1,1,H,W]
float32 in [0,1], top_k: int, score_threshold: float) -> (keypoints [N,2] px, scores [N]
heatmap logits, descriptors [N,128] L2-normalized, score_map [1,1,H,W] heatmap logits).
Exit code 2 when the weight file is missing.
"""
import argparse
import os
import sys
import warnings

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import disk  # noqa: E402
from export_aliked import parse_size  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--weights", default=None, help="depth-save.pth of cvlab-epfl/disk")
    ap.add_argument("--random", action="store_true", help="seeded random weights (tests only)")
    ap.add_argument("--onnx-size", type=parse_size, default=(752, 480))
    ap.add_argument("--onnx-top-k", type=int, default=1000)
    args = ap.parse_args(argv)
    if args.random == (args.weights is not None):
        print("export_disk: give exactly one of --weights FILE or --random", file=sys.stderr)
        return 2
    if args.random:
        torch.manual_seed(0)
        model = disk.DISK().eval()
        name = "disk-random"
    else:
        if not os.path.isfile(args.weights):
            print("export_disk: missing weights %s (scripts/fetch_models.sh downloads "
                  "depth-save.pth)" % args.weights, file=sys.stderr)
            return 2
        try:
            model = disk.load(args.weights)
        except (ValueError, RuntimeError) as e:
            print("export_disk: %s" % e, file=sys.stderr)
            return 2
        name = "disk"
    os.makedirs(args.out, exist_ok=True)
    pt = os.path.join(args.out, name + ".pt")
    torch.jit.script(model).save(pt)
    w, h = args.onnx_size
    onnx_path = os.path.join(args.out, name + ".onnx")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(disk.DISKFixedK(model, args.onnx_top_k).eval(), (torch.zeros(1, 1, h, w),),
                          onnx_path, opset_version=16, input_names=["image"],
                          output_names=["keypoints", "scores", "descriptors", "score_map"])
    import onnx
    onnx.checker.check_model(onnx.load(onnx_path))
    print("wrote %s and %s" % (pt, onnx_path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
