"""DISK feature extractor (Tyszkiewicz, Fua, Trulls, "DISK: Learning local features with
policy gradient", NeurIPS 2020), written for dkvins in plain tensor ops.

Network: the thin U-Net of the authors' `unets` package, in the parameter layout of the
official checkpoint `depth-save.pth` (cvlab-epfl/disk; state dict under key 'extractor'):
  unet.path_down.i = Sequential(downsample, Sequential(norm, gate, dropout, conv))
      i = 0: no downsample, no norm/gate; else 2x2 average pooling, InstanceNorm2d (no affine),
      PReLU(in channels); conv 5x5 'same' with bias. Channels 3 -> 16 -> 32 -> 64 -> 64 -> 64.
  unet.path_up.j = (bilinear x2 upsample, concat with the skip, Sequential(norm, gate,
      dropout, conv)); channels (64+64)->64, (64+64)->64, (64+32)->64, (64+16)->129.
Output channels 0..127 are dense descriptors, channel 128 the detection heatmap (logits).
Inference detection (paper Sec. 3.3 / the authors' `heatmap_to_keypoints`): 5x5 NMS (a pixel
is kept when it is the arg-max of its window), heatmap > threshold, top-k by heatmap value;
descriptors read at the keypoint pixels and L2-normalized.
"""
from typing import Tuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

DOWN = [16, 32, 64, 64, 64]
UP = [64, 64, 64]          # + (desc_dim + 1) for the last up block
KERNEL = 5


class AvgDown(nn.Module):
    def forward(self, x: Tensor) -> Tensor:
        return F.avg_pool2d(x, 2)


def unet_conv(cin: int, cout: int, size: int, first: bool) -> nn.Sequential:
    """(norm, gate, dropout, conv) as one Sequential, the order of the authors' blocks."""
    if first:
        norm: nn.Module = nn.Sequential()
        gate: nn.Module = nn.Sequential()
    else:
        norm = nn.InstanceNorm2d(cin)
        gate = nn.PReLU(cin)
    return nn.Sequential(norm, gate, nn.Sequential(), nn.Conv2d(cin, cout, size, padding=size // 2, bias=True))


class UpBlock(nn.Module):
    def __init__(self, bottom: int, horizontal: int, out: int, size: int):
        super().__init__()
        self.conv = unet_conv(bottom + horizontal, out, size, False)

    def forward(self, bot: Tensor, hor: Tensor) -> Tensor:
        up = F.interpolate(bot, scale_factor=2.0, mode="bilinear", align_corners=False)
        return self.conv(torch.cat([up, hor], dim=1))


class Unet(nn.Module):
    def __init__(self, in_features: int, down, up, size: int):
        super().__init__()
        dims = [in_features] + list(down)
        self.path_down = nn.ModuleList()
        for i in range(len(down)):
            ds: nn.Module = nn.Sequential() if i == 0 else AvgDown()
            self.path_down.append(nn.Sequential(ds, unet_conv(dims[i], dims[i + 1], size, i == 0)))
        bots = [down[-1]] + list(up)
        hors = dims[-2::-1]
        self.path_up = nn.ModuleList([UpBlock(b, h, o, size) for b, h, o in zip(bots, hors, up)])

    def forward(self, x: Tensor) -> Tensor:
        skips = [x]
        for layer in self.path_down:
            skips.append(layer(skips[-1]))
        f = skips[-1]
        n = len(skips)
        i = 0
        for layer in self.path_up:
            f = layer(f, skips[n - 2 - i])
            i += 1
        return f


def nms_mask(heat: Tensor, window: int, threshold: float) -> Tensor:
    """heat [1,1,H,W] -> bool [H*W]: pixel is the arg-max of its window and above threshold."""
    h, w = heat.shape[2], heat.shape[3]
    _, ix = F.max_pool2d(heat, window, 1, window // 2, return_indices=True)
    own = torch.arange(h * w, device=heat.device).view(1, 1, h, w)
    return ((ix == own) & (heat > threshold)).reshape(-1)


def detect(heat: Tensor, top_k: int, threshold: float, window: int = 5) -> Tuple[Tensor, Tensor]:
    """NMS + threshold + top-k on a heatmap [1,1,H,W] -> (keypoints [N,2] (x,y) integer px as
    float, scores [N] heatmap values), strongest first."""
    w = heat.shape[3]
    flat = heat.reshape(-1)
    cand = torch.nonzero(nms_mask(heat, window, threshold)).reshape(-1)
    k = min(top_k, int(cand.shape[0]))
    top = torch.topk(flat[cand], k)
    idx = cand[top.indices]
    xy = torch.stack([idx % w, torch.div(idx, w, rounding_mode="floor")], 1).to(heat.dtype)
    return xy, top.values


class DISK(nn.Module):
    def __init__(self, desc_dim: int = 128):
        super().__init__()
        self.desc_dim = desc_dim
        self.unet = Unet(3, DOWN, UP + [desc_dim + 1], KERNEL)

    def dense(self, image: Tensor) -> Tuple[Tensor, Tensor]:
        """image [1,1|3,H,W] in [0,1] -> (descriptors [1,D,H,W] raw, heatmap [1,1,H,W]);
        zero-pads right/bottom to multiples of 16 (4 poolings) and crops back."""
        if image.shape[1] == 1:
            image = image.expand(-1, 3, -1, -1)
        h, w = image.shape[2], image.shape[3]
        ph = (16 - h % 16) % 16
        pw = (16 - w % 16) % 16
        out = self.unet(F.pad(image, [0, pw, 0, ph]))[:, :, :h, :w]
        return out[:, :self.desc_dim], out[:, self.desc_dim:]

    def forward(self, image: Tensor, top_k: int, score_threshold: float
                ) -> Tuple[Tensor, Tensor, Tensor, Tensor]:
        """image [1,1,H,W] gray in [0,1] -> (keypoints [N,2] (x,y) px, scores [N] (heatmap
        logits), descriptors [N,D] L2-normalized, score_map [1,1,H,W] (heatmap logits));
        N <= top_k, strongest first. score_threshold applies to the heatmap logits."""
        if image.dim() != 4 or image.shape[0] != 1 or (image.shape[1] != 1 and image.shape[1] != 3):
            raise ValueError("DISK: image must be [1,1,H,W] or [1,3,H,W], got " + str(image.shape))
        if top_k < 0:
            raise ValueError("DISK: top_k must be >= 0, got " + str(top_k))
        desc, heat = self.dense(image)
        kp, sc = detect(heat, top_k, score_threshold)
        w = heat.shape[3]
        idx = kp[:, 1].long() * w + kp[:, 0].long()
        d = desc[0].reshape(self.desc_dim, -1)[:, idx].t()
        return kp, sc, F.normalize(d, p=2.0, dim=1), heat


class DISKFixedK(nn.Module):
    """ONNX-friendly: fixed top_k, no threshold, no data-dependent shapes (max-pool equality
    NMS, equal to the arg-max test except on exact ties)."""

    def __init__(self, model: DISK, top_k: int):
        super().__init__()
        self.model = model
        self.top_k = top_k

    def forward(self, image: Tensor) -> Tuple[Tensor, Tensor, Tensor, Tensor]:
        desc, heat = self.model.dense(image)
        w = heat.shape[3]
        keep = heat == F.max_pool2d(heat, 5, 1, 2)
        masked = torch.where(keep, heat, torch.full_like(heat, -1e9)).reshape(-1)
        top = torch.topk(masked, self.top_k)
        idx = top.indices
        kp = torch.stack([idx % w, torch.div(idx, w, rounding_mode="floor")], 1).to(heat.dtype)
        d = desc[0].reshape(self.model.desc_dim, -1)[:, idx].t()
        return kp, top.values, F.normalize(d, p=2.0, dim=1), heat


def load(path: str) -> DISK:
    """Loads the official checkpoint layout ({'extractor': state_dict}) strictly; eval mode."""
    ckpt = torch.load(path, map_location="cpu")
    if not isinstance(ckpt, dict) or "extractor" not in ckpt:
        raise ValueError("%s: not a DISK checkpoint (expected a dict with key 'extractor')" % path)
    model = DISK()
    model.load_state_dict(ckpt["extractor"], strict=True)
    return model.eval()
