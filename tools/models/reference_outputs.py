"""Writes the outputs of an exported TorchScript model on a real image, for the C++ (LibTorch)
parity test to compare against (to 1e-4).

    extractor:  python3 tools/models/reference_outputs.py --model DIR/xfeat.pt --image L.png
                    --out FILE.bin [--top-k 1024] [--score-threshold 0.05]
    matcher:    python3 tools/models/reference_outputs.py --model DIR/lighterglue-xfeat.pt
                    --extractor DIR/xfeat.pt --image L.png --image1 R.png --out FILE.bin
                    [--top-k 1024] [--depth-confidence 0.95] [--width-confidence 0.99]
                    [--filter-threshold 0.1]

File format (model_io.write_tensors; little endian):
    int64 count
    count times: int64 ndims, int64 dims[ndims], float32 data[prod(dims)] row-major
(integer tensors are stored as float32, exact below 2^24; a 0-d tensor has ndims 0, one value).
Tensor order:
  extractor: 0 params [top_k, score_threshold]; 1 image [1,1,H,W] (the exact input, gray in
             [0,1]); 2 keypoints [N,2]; 3 scores [N]; 4 descriptors [N,D]; 5 score_map [1,1,H,W]
  matcher:   0 params [depth_confidence, width_confidence, filter_threshold]; 1 kpts0 [N,2];
             2 kpts1 [M,2]; 3 desc0 [N,D]; 4 desc1 [M,D]; 5 image_size [2] (w, h);
             6 matches [K,2]; 7 scores [K]; 8 layers_used [] (0-d)
The matcher's inputs come from the extractor on both images, so C++ can feed them unchanged.
"""
import argparse
import os
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import model_io  # noqa: E402


def n_forward_args(module):
    return len(module.forward.schema.arguments) - 1  # minus self


def load_image(path):
    if not os.path.isfile(path):
        raise FileNotFoundError('image not found: %s' % path)
    return torch.from_numpy(model_io.load_gray(path))[None, None]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--model', required=True)
    p.add_argument('--image', required=True)
    p.add_argument('--image1')
    p.add_argument('--extractor')
    p.add_argument('--out', required=True)
    p.add_argument('--top-k', type=int, default=1024)
    p.add_argument('--score-threshold', type=float, default=0.05)
    p.add_argument('--depth-confidence', type=float, default=0.95)
    p.add_argument('--width-confidence', type=float, default=0.99)
    p.add_argument('--filter-threshold', type=float, default=0.1)
    a = p.parse_args(argv)
    try:
        for f in (a.model, a.extractor):
            if f is not None and not os.path.isfile(f):
                raise FileNotFoundError('model not found: %s' % f)
        torch.set_num_threads(1)  # deterministic reference
        model = torch.jit.load(a.model).eval()
        with torch.no_grad():
            if n_forward_args(model) == 3:
                img = load_image(a.image)
                outs = model(img, a.top_k, a.score_threshold)
                tensors = [torch.tensor([a.top_k, a.score_threshold]), img] + list(outs)
            elif n_forward_args(model) == 8:
                if not a.extractor or not a.image1:
                    raise ValueError('a matcher needs --extractor and --image1')
                ext = torch.jit.load(a.extractor).eval()
                img0, img1 = load_image(a.image), load_image(a.image1)
                k0, _, d0, _ = ext(img0, a.top_k, a.score_threshold)
                k1, _, d1, _ = ext(img1, a.top_k, a.score_threshold)
                size = torch.tensor([img0.shape[3], img0.shape[2]], dtype=torch.float32)
                m, s, layers = model(k0, k1, d0, d1, size, a.depth_confidence, a.width_confidence,
                                     a.filter_threshold)
                tensors = [torch.tensor([a.depth_confidence, a.width_confidence, a.filter_threshold]),
                           k0, k1, d0, d1, size, m, s, layers]
            else:
                raise ValueError('%s: forward has %d arguments; expected an extractor (3) or a matcher (8)'
                                 % (a.model, n_forward_args(model)))
    except (FileNotFoundError, ValueError) as e:
        print('reference_outputs: %s' % e, file=sys.stderr)
        return 2
    model_io.write_tensors(a.out, [t.detach().float().numpy() for t in tensors])
    print('wrote %s (%d tensors)' % (a.out, len(tensors)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
