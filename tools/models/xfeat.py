"""XFeat (Potje et al., "XFeat: Accelerated Features for Lightweight Image Matching", CVPR 2024),
our own definition, with batch norm folded into the convolutions (plain conv + bias), so the
initializers of ../shared/models/xfeat/xfeat_1024_640x360.onnx load onto it (load_from_onnx).

Network (paper Sec. 3, Fig. 3): instance-normalised gray image -> block1 (1/4) + skip (avg-pool 4,
1x1 conv) -> block2 -> block3 (1/8) -> block4 (1/16) -> block5 (1/32); block4 and block5 are
upsampled bilinearly to 1/8 and summed with block3 -> fusion -> 64-d dense descriptors and a
reliability (heatmap) head; the keypoint head sees the image unfolded into 8x8 cells (64 channels)
and gives 65 logits per cell (64 positions + dustbin).

Extraction (as the authors' detectAndCompute, and the ONNX graph): the input is resized
(bilinear, align_corners=False) to the nearest lower multiple of 32 in each axis, keypoints are
mapped back by the ratio (so any H, W works, 752x480 -> 736x480); keypoint heat = softmax of the
65 logits, dustbin dropped, pixel-shuffled to full resolution; NMS = 5x5 max-pool and heat >
score_threshold (XFeat's detection threshold, 0.05); score = heat (nearest) * reliability
(bilinear) at the keypoint; sorted by score, top_k kept, then score > 0; descriptors sampled
from the L2-normalised dense map with *bicubic* grid_sample (align_corners=False, grid normalised
by (W-1, H-1) as XFeat's InterpolateSparse2d does; the ONNX graph does the same) and
L2-normalised again.
"""
from typing import List, Tuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn


class BasicLayer(nn.Module):
    """Conv (batch norm folded into its weight and bias) + ReLU; indices as XFeat's (0 conv, 2 relu)."""

    def __init__(self, cin: int, cout: int, stride: int = 1, kernel: int = 3):
        super().__init__()
        self.layer = nn.Sequential(nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=True),
                                   nn.Identity(), nn.ReLU(inplace=False))

    def forward(self, x):
        return self.layer(x)


class XFeatNet(nn.Module):
    """The dense network: image [B,1,H,W] (H, W multiples of 32) -> (feats [B,64,H/8,W/8],
    keypoint logits [B,65,H/8,W/8], reliability [B,1,H/8,W/8])."""

    def __init__(self):
        super().__init__()
        self.skip1 = nn.Sequential(nn.AvgPool2d(4, stride=4), nn.Conv2d(1, 24, 1))
        self.block1 = nn.Sequential(BasicLayer(1, 4), BasicLayer(4, 8, 2), BasicLayer(8, 8),
                                    BasicLayer(8, 24, 2))
        self.block2 = nn.Sequential(BasicLayer(24, 24), BasicLayer(24, 24))
        self.block3 = nn.Sequential(BasicLayer(24, 64, 2), BasicLayer(64, 64), BasicLayer(64, 64, 1, 1))
        self.block4 = nn.Sequential(BasicLayer(64, 64, 2), BasicLayer(64, 64), BasicLayer(64, 64))
        self.block5 = nn.Sequential(BasicLayer(64, 128, 2), BasicLayer(128, 128), BasicLayer(128, 128),
                                    BasicLayer(128, 64, 1, 1))
        self.block_fusion = nn.Sequential(BasicLayer(64, 64), BasicLayer(64, 64), nn.Conv2d(64, 64, 1))
        self.heatmap_head = nn.Sequential(BasicLayer(64, 64, 1, 1), BasicLayer(64, 64, 1, 1),
                                          nn.Conv2d(64, 1, 1), nn.Sigmoid())
        self.keypoint_head = nn.Sequential(BasicLayer(64, 64, 1, 1), BasicLayer(64, 64, 1, 1),
                                           BasicLayer(64, 64, 1, 1), nn.Conv2d(64, 65, 1))

    @staticmethod
    def unfold8(x: torch.Tensor) -> torch.Tensor:
        """[B,C,H,W] -> [B,C*64,H/8,W/8], channel = c*64 + dy*8 + dx (space-to-depth)."""
        b, c, h, w = x.shape
        x = x.reshape(b, c, h // 8, 8, w // 8, 8).permute(0, 1, 3, 5, 2, 4)
        return x.reshape(b, c * 64, h // 8, w // 8)

    def forward(self, image: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        # Instance norm without affine (eps 1e-5), written out so ONNX export sees no channel count.
        mu = image.mean(dim=[2, 3], keepdim=True)
        var = ((image - mu) ** 2).mean(dim=[2, 3], keepdim=True)
        x = (image - mu) / torch.sqrt(var + 1e-5)
        # Channels-last activations (weights too, see xfeat_from_onnx): oneDNN's convolutions
        # with 4-128 channels run ~1.5x faster in NHWC on this CPU; values are unchanged.
        x = x.contiguous(memory_format=torch.channels_last)
        x1 = self.block1(x)
        x2 = self.block2(x1 + self.skip1(x))
        x3 = self.block3(x2)
        x4 = self.block4(x3)
        x5 = self.block5(x4)
        size = [x3.shape[-2], x3.shape[-1]]
        x4 = F.interpolate(x4, size=size, mode='bilinear', align_corners=False)
        x5 = F.interpolate(x5, size=size, mode='bilinear', align_corners=False)
        feats = self.block_fusion(x3 + x4 + x5)
        return feats, self.keypoint_head(self.unfold8(x)), self.heatmap_head(feats)


def keypoint_heat(logits: torch.Tensor) -> torch.Tensor:
    """65 logits per 8x8 cell -> full-resolution heat [B,1,8h,8w] (softmax, dustbin dropped)."""
    p = torch.softmax(logits, dim=1)[:, :64]
    b, _, h, w = p.shape
    p = p.permute(0, 2, 3, 1).reshape(b, h, w, 8, 8).permute(0, 1, 3, 2, 4)
    return p.reshape(b, 1, h * 8, w * 8)


def sample_sparse(x: torch.Tensor, pts: torch.Tensor, h: int, w: int, mode: str) -> torch.Tensor:
    """x [1,C,h',w'] at pixel positions pts [N,2] of an (h, w) image -> [N,C]; the grid is
    normalised by (w-1, h-1) with align_corners=False, as XFeat's InterpolateSparse2d."""
    scale = torch.tensor([w - 1, h - 1], dtype=pts.dtype, device=pts.device)
    grid = (2.0 * (pts / scale) - 1.0).reshape(1, 1, -1, 2)
    out = F.grid_sample(x, grid, mode=mode, padding_mode='zeros', align_corners=False)
    return out[0, :, 0, :].t()


class XFeat(nn.Module):
    """Extractor: forward(image [1,1,H,W] gray in [0,1], top_k, score_threshold) ->
    (keypoints [N,2] (x, y) input pixels, scores [N], descriptors [N,64], score_map [1,1,H,W]).
    score_map is the keypoint heat (before NMS and reliability), resized to the input size.
    top_k <= 0 keeps every keypoint."""

    def __init__(self):
        super().__init__()
        self.net = XFeatNet()
        self.onnx_export = False

    def forward(self, image: torch.Tensor, top_k: int, score_threshold: float
                ) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        if image.dim() != 4 or image.shape[0] != 1 or image.shape[1] != 1:
            raise ValueError('XFeat: expected image [1,1,H,W], got ' + str(image.shape))
        h, w = image.shape[2], image.shape[3]
        if h < 32 or w < 32:
            raise ValueError('XFeat: image must be at least 32x32, got ' + str(image.shape))
        h32, w32 = h // 32 * 32, w // 32 * 32
        x = image
        if h32 != h or w32 != w:
            x = F.interpolate(image, size=[h32, w32], mode='bilinear', align_corners=False)
        feats, logits, reliability = self.net(x)
        dense = F.normalize(feats, dim=1)
        heat = keypoint_heat(logits)
        # NMS: local maxima of a 5x5 window above the detection threshold.
        # The 5x5 max is separable (exact): two 1-D passes cost half of one 2-D pass.
        peak = F.max_pool2d(F.max_pool2d(heat, (1, 5), 1, (0, 2)), (5, 1), 1, (2, 0))
        mask = (heat == peak) & (heat > score_threshold)
        kpts = torch.nonzero(mask[0, 0]).flip(-1).to(torch.float32)
        scores = sample_sparse(heat, kpts, h32, w32, 'nearest')[:, 0] * \
            sample_sparse(reliability, kpts, h32, w32, 'bilinear')[:, 0]
        # XFeat marks (0, 0) as padding; kept for parity with the authors' graph.
        scores = torch.where((kpts == 0).all(dim=1), torch.full_like(scores, -1.0), scores)
        if self.onnx_export:  # exports as TopK, which breaks ties by the lower index too
            order = torch.argsort(scores, descending=True)
        else:
            order = torch.sort(scores, stable=True, descending=True)[1]
        if top_k > 0:
            order = order[:top_k]
        kpts, scores = kpts[order], scores[order]
        valid = scores > 0
        kpts, scores = kpts[valid], scores[valid]
        desc = F.normalize(sample_sparse(dense, kpts, h32, w32, 'bicubic'), dim=-1)
        ratio = torch.tensor([w / w32, h / h32], dtype=torch.float32, device=kpts.device)
        score_map = heat
        if h32 != h or w32 != w:
            score_map = F.interpolate(heat, size=[h, w], mode='bilinear', align_corners=False)
        return kpts * ratio, scores, desc, score_map


def _module_name(node_output: str) -> str:
    """ONNX node output '/net/block1/block1.0/layer/layer.0/Conv_output_0' -> 'block1.0.layer.0'."""
    parts = node_output.strip('/').split('/')[1:-1]  # drop 'net' and the op name
    path: List[str] = []
    for p in parts:
        if path and p.startswith(path[-1] + '.'):
            path[-1] = p
        else:
            path.append(p)
    return '.'.join(path)


def load_from_onnx(model: XFeat, onnx_path: str) -> XFeat:
    """Loads the conv weights of the ONNX graph by following its Conv nodes: each node's output
    name gives the module path. Asserts every initializer of a Conv is used exactly once, every
    conv of the network gets exactly one, and shapes match."""
    import onnx
    from onnx import numpy_helper
    m = onnx.load(onnx_path)
    inits = {i.name: numpy_helper.to_array(i) for i in m.graph.initializer}
    convs = {n: mod for n, mod in model.net.named_modules() if isinstance(mod, nn.Conv2d)}
    used, assigned = set(), set()
    for node in m.graph.node:
        if node.op_type != 'Conv':
            continue
        name = _module_name(node.output[0])
        if name not in convs:
            raise KeyError('XFeat: ONNX conv %s has no module in the network' % name)
        if name in assigned:
            raise KeyError('XFeat: module %s assigned twice' % name)
        mod = convs[name]
        for param, iname in ((mod.weight, node.input[1]), (mod.bias, node.input[2])):
            if iname in used:
                raise KeyError('XFeat: initializer %s used twice' % iname)
            arr = inits[iname]
            if tuple(arr.shape) != tuple(param.shape):
                raise ValueError('XFeat: %s shape %s != %s for %s' % (iname, arr.shape, tuple(param.shape), name))
            with torch.no_grad():
                param.copy_(torch.from_numpy(arr.copy()))
            used.add(iname)
        assigned.add(name)
    missing = sorted(set(convs) - assigned)
    if missing:
        raise KeyError('XFeat: convs without ONNX weights: %s' % missing)
    float_inits = {k for k, v in inits.items() if v.dtype == np.float32 and v.ndim >= 1 and v.size > 3}
    unused = sorted(k for k in float_inits - used if k.startswith(('net.', 'onnx::Conv')))
    if unused:
        raise KeyError('XFeat: ONNX weights not used: %s' % unused)
    return model


def xfeat_from_onnx(onnx_path: str) -> XFeat:
    return load_from_onnx(XFeat(), onnx_path).eval().to(memory_format=torch.channels_last)


class XFeatOnnx(nn.Module):
    """ONNX export wrapper: fixed top_k and threshold (ONNX has no scalar arguments here)."""

    def __init__(self, model: XFeat, top_k: int = 1024, score_threshold: float = 0.05):
        super().__init__()
        self.model, self.top_k, self.score_threshold = model, top_k, score_threshold
        model.onnx_export = True

    def forward(self, image: torch.Tensor):
        return self.model(image, self.top_k, self.score_threshold)
