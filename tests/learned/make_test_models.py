"""Writes small TorchScript models that follow the extractor / matcher contracts of src/learned,
with outputs known in closed form, for the C++ runtime tests (no weights needed).

usage: /usr/bin/python3 make_test_models.py OUT_DIR

- tiny_extractor.pt: score_map = the image; keypoints = strict 3x3 local maxima above the
  threshold, top_k by score; descriptor of (x, y) = [cos(x/10), sin(x/10), cos(y/10), sin(y/10)]/sqrt(2).
- tiny_matcher.pt: mutual nearest neighbour on desc0 @ desc1^T, score = cosine, kept above
  filter_threshold; layers_used = 2 when depth_confidence > 0 else 3.
- wrong_contract.pt: forward(x) -> x.   wrong_output.pt: extractor signature, keypoints [N,3].
- tiny_extractor_ref.bin: the tiny extractor's outputs on the image pattern_image(48, 64) in the
  reference format (int64 count; per tensor int64 ndims, int64 dims, float32 data).
"""
import os
import struct
import sys
from typing import Tuple

import torch
import torch.nn.functional as F


class TinyExtractor(torch.nn.Module):
    def forward(self, image: torch.Tensor, top_k: int, score_threshold: float
                ) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        s = image
        w = s.shape[3]
        pooled = F.max_pool2d(s, 3, 1, 1)
        keep = (s == pooled) & (s > score_threshold)
        flat = torch.where(keep, s, torch.full_like(s, -1.0)).flatten()
        k = min(top_k, int(keep.sum().item()))
        scores, idx = torch.topk(flat, k)
        x = (idx % w).float()
        y = torch.div(idx, w, rounding_mode="floor").float()
        kp = torch.stack([x, y], 1)
        d = torch.stack([torch.cos(x / 10), torch.sin(x / 10), torch.cos(y / 10), torch.sin(y / 10)], 1) / (2 ** 0.5)
        return kp, scores, d, s


class TinyMatcher(torch.nn.Module):
    def forward(self, kpts0: torch.Tensor, kpts1: torch.Tensor, desc0: torch.Tensor, desc1: torch.Tensor,
                image_size: torch.Tensor, depth_confidence: float, width_confidence: float,
                filter_threshold: float) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        sim = desc0 @ desc1.t()
        best1 = sim.argmax(1)
        best0 = sim.argmax(0)
        i0 = torch.arange(sim.shape[0])
        mutual = best0[best1] == i0
        sc = sim.max(1).values
        ok = mutual & (sc > filter_threshold)
        matches = torch.stack([i0[ok], best1[ok]], 1)
        layers = torch.tensor(2 if depth_confidence > 0 else 3, dtype=torch.int64)
        return matches, sc[ok], layers


class WrongContract(torch.nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


class WrongOutput(torch.nn.Module):
    def forward(self, image: torch.Tensor, top_k: int, score_threshold: float
                ) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        n = min(top_k, 3)
        return torch.zeros(n, 3), torch.zeros(n), torch.zeros(n, 4), image


def pattern_image(h: int, w: int) -> torch.Tensor:
    """Deterministic 8-bit pattern with many distinct local maxima (the C++ test builds the same)."""
    y, x = torch.meshgrid(torch.arange(h), torch.arange(w), indexing="ij")
    v = (x * 37 + y * 91 + x * y * 13) % 251
    return (v.float() / 255.0).reshape(1, 1, h, w)


def write_reference(path: str, tensors) -> None:
    with open(path, "wb") as f:
        f.write(struct.pack("<q", len(tensors)))
        for t in tensors:
            t = t.detach().float().contiguous()
            f.write(struct.pack("<q", t.dim()))
            f.write(struct.pack("<%dq" % t.dim(), *t.shape))
            f.write(t.numpy().astype("<f4").tobytes())


def save(module: torch.nn.Module, path: str) -> None:
    tmp = "%s.tmp%d" % (path, os.getpid())
    torch.jit.save(torch.jit.script(module), tmp)
    os.replace(tmp, path)  # atomic: concurrent test processes never see half a file


def main() -> None:
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    save(TinyExtractor(), os.path.join(out, "tiny_extractor.pt"))
    save(TinyMatcher(), os.path.join(out, "tiny_matcher.pt"))
    save(WrongContract(), os.path.join(out, "wrong_contract.pt"))
    save(WrongOutput(), os.path.join(out, "wrong_output.pt"))
    ref = os.path.join(out, "tiny_extractor_ref.bin")
    with torch.no_grad():
        write_reference(ref + ".tmp%d" % os.getpid(), TinyExtractor()(pattern_image(48, 64), 50, 0.1))
    os.replace(ref + ".tmp%d" % os.getpid(), ref)
    stamp = os.path.join(out, "stamp")
    with open(stamp + ".tmp%d" % os.getpid(), "w") as f:
        f.write("ok\n")
    os.replace(stamp + ".tmp%d" % os.getpid(), stamp)


if __name__ == "__main__":
    main()
