#!/usr/bin/python3
"""Exports ALIKED (t16 / n16 / n32) with the authors' weights to TorchScript and ONNX.

  /usr/bin/python3 tools/models/export_aliked.py --out DIR [--variant t16|n16|n32|all]
      [--weights-dir ../shared/models/aliked] [--onnx-size 752x480] [--onnx-top-k 1000]

Writes DIR/aliked-<v>.pt (torch.jit.script: forward(image [1,1,H,W] float32 in [0,1],
top_k: int, score_threshold: float) -> (keypoints [N,2] px (x,y), scores [N],
descriptors [N,D] L2-normalized, score_map [1,1,H,W]); any H, W; dynamic top_k) and
DIR/aliked-<v>.onnx (fixed image size and top_k, no threshold; checked with onnx.checker).
Exit code 2 when a weight file is missing.
"""
import argparse
import os
import sys
import warnings

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import aliked  # noqa: E402

VARIANTS = ["t16", "n16", "n32"]


def default_weights_dir() -> str:
    src = os.environ.get("DKVINS_SOURCE_DIR",
                         os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    return os.path.normpath(os.path.join(src, "..", "shared", "models", "aliked"))


def parse_size(text: str):
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError("--onnx-size must be WxH, e.g. 752x480, got '%s'" % text)


def export_variant(variant: str, weights: str, out: str, size, top_k: int) -> None:
    model = aliked.load(variant, weights)
    pt = os.path.join(out, "aliked-%s.pt" % variant)
    torch.jit.script(model).save(pt)
    w, h = size
    onnx_path = os.path.join(out, "aliked-%s.onnx" % variant)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(aliked.ALIKEDFixedK(model, top_k).eval(), (torch.zeros(1, 1, h, w),),
                          onnx_path, opset_version=16, input_names=["image"],
                          output_names=["keypoints", "scores", "descriptors", "score_map"])
    import onnx
    onnx.checker.check_model(onnx.load(onnx_path))
    print("wrote %s and %s (ONNX %dx%d, top_k %d)" % (pt, onnx_path, w, h, top_k))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="output folder (created)")
    ap.add_argument("--variant", default="all", choices=VARIANTS + ["all"])
    ap.add_argument("--weights-dir", default=None,
                    help="folder with aliked-<v>.pth (default ../shared/models/aliked)")
    ap.add_argument("--onnx-size", type=parse_size, default=(752, 480), help="WxH of the ONNX input")
    ap.add_argument("--onnx-top-k", type=int, default=1000)
    args = ap.parse_args(argv)
    wdir = args.weights_dir or default_weights_dir()
    variants = VARIANTS if args.variant == "all" else [args.variant]
    missing = [os.path.join(wdir, "aliked-%s.pth" % v) for v in variants
               if not os.path.isfile(os.path.join(wdir, "aliked-%s.pth" % v))]
    if missing:
        print("export_aliked: missing weights: %s (pass --weights-dir)" % ", ".join(missing),
              file=sys.stderr)
        return 2
    if args.onnx_top_k <= 0:
        print("export_aliked: --onnx-top-k must be > 0", file=sys.stderr)
        return 1
    os.makedirs(args.out, exist_ok=True)
    for v in variants:
        export_variant(v, os.path.join(wdir, "aliked-%s.pth" % v), args.out, args.onnx_size,
                       args.onnx_top_k)
    return 0


if __name__ == "__main__":
    sys.exit(main())
