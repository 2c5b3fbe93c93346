"""ALIKED keypoint detector and descriptor (Zhao et al., "ALIKED: A Lighter Keypoint and
Descriptor Extraction Network via Deformable Transformation", IEEE TIM 2023), written for
dkvins with plain tensor ops only, so that TorchScript / ONNX exports run without
torchvision's compiled operators.

Layout (Sec. III of the paper; parameter names follow the authors' published state dicts):
  block1 ConvBlock (2x conv3x3+BN+SELU) at 1/1, block2 ResBlock at 1/2, block3/block4
  ResBlocks with deformable 3x3 convolutions at 1/8 and 1/32; conv1..4 (1x1) reduce each
  scale to dim/4 channels, bilinear upsampling (align_corners) + concat give the dim-channel
  feature map; score_head -> sigmoid score map; DKD (Sec. III-C) picks keypoints; SDDH
  (Sec. III-D) samples M deformable positions per keypoint and aggregates them.

Two evaluation paths give the same numbers (to float rounding):
  * dense_maps(): the literal dense feature / score maps of the paper (used by tests);
  * forward(): never builds the dim x H x W feature map. The first score-head layer is a
    1x1 conv, which commutes with the (linear) upsampling, so it runs on the low-resolution
    maps; descriptor features are evaluated only at the pixels SDDH reads ("gather"
    formulation). This is what makes 752x480 fast on two CPU cores.
"""
from typing import List, Tuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

# name -> (c1, c2, c3, c4, dim, K (SDDH patch size), M (SDDH sample count))
CONFIGS = {
    "t16": (8, 16, 32, 64, 64, 3, 16),
    "n16": (16, 32, 64, 128, 128, 3, 16),
    "n16rot": (16, 32, 64, 128, 128, 3, 16),
    "n32": (16, 32, 64, 128, 128, 3, 32),
}

# DKD settings of the authors: soft-detection radius 2 (5x5 window), soft-argmax temperature
# 0.1 (TorchScript reads them as module attributes ALIKED.rad / ALIKED.temperature).
DKD_RADIUS = 2
DKD_TEMPERATURE = 0.1


def conv3x3(cin: int, cout: int, bias: bool = False) -> nn.Conv2d:
    return nn.Conv2d(cin, cout, 3, 1, 1, bias=bias)


def conv1x1(cin: int, cout: int, bias: bool = False) -> nn.Conv2d:
    return nn.Conv2d(cin, cout, 1, 1, 0, bias=bias)


def bilinear_zero(x: Tensor, px: Tensor, py: Tensor) -> Tensor:
    """Bilinear sampling of x [B,C,H,W] at pixel coordinates px, py [B,P,Q] (x right, y down),
    corners outside the map read as zero (the convention of deformable convolution and of
    grid_sample(align_corners=True, padding_mode='zeros')). Returns [B,C,P,Q]."""
    h, w = x.shape[2], x.shape[3]
    gx = px * (2.0 / max(w - 1, 1)) - 1.0
    gy = py * (2.0 / max(h - 1, 1)) - 1.0
    grid = torch.stack([gx, gy], dim=-1)
    return F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=True)


class DeformConv3x3(nn.Module):
    """Deformable 3x3 convolution (Dai et al. 2017, DCNv1, no modulation mask), stride 1,
    padding 1. offset_conv predicts 18 channels: for kernel tap k (row-major), channel 2k is
    the y offset and 2k+1 the x offset. Offsets are clamped to max(H,W)/4 as in ALIKED.
    Implementation: one grid_sample gathers the 9 shifted copies of x, then one matmul."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.offset_conv = nn.Conv2d(cin, 18, 3, 1, 1, bias=True)
        self.regular_conv = nn.Conv2d(cin, cout, 3, 1, 1, bias=False)

    def forward(self, x: Tensor) -> Tensor:
        b, c, h, w = x.shape
        max_offset = float(max(h, w)) / 4.0
        off = self.offset_conv(x).clamp(-max_offset, max_offset).view(b, 9, 2, h, w)
        ys = torch.arange(h, dtype=x.dtype, device=x.device).view(1, 1, h, 1)
        xs = torch.arange(w, dtype=x.dtype, device=x.device).view(1, 1, 1, w)
        k = torch.arange(9, device=x.device)
        ky = (torch.div(k, 3, rounding_mode="floor") - 1).to(x.dtype).view(1, 9, 1, 1)
        kx = (k % 3 - 1).to(x.dtype).view(1, 9, 1, 1)
        py = ys + ky + off[:, :, 0]   # [B,9,H,W]
        px = xs + kx + off[:, :, 1]
        cols = bilinear_zero(x, px.reshape(b, 9 * h, w), py.reshape(b, 9 * h, w))  # [B,C,9H,W]
        cols = cols.reshape(b, c * 9, h * w)                  # index c*9+k, as weight.view(O, C*9)
        wmat = self.regular_conv.weight.reshape(self.regular_conv.out_channels, c * 9)
        return torch.matmul(wmat, cols).view(b, -1, h, w)


class ConvBlock(nn.Module):
    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.conv1 = conv3x3(cin, cout)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = conv3x3(cout, cout)
        self.bn2 = nn.BatchNorm2d(cout)

    def forward(self, x: Tensor) -> Tensor:
        x = F.selu(self.bn1(self.conv1(x)))
        return F.selu(self.bn2(self.conv2(x)))


class ResBlock(nn.Module):
    """ResNet basic block with SELU, 1x1 conv (with bias) on the identity path."""

    def __init__(self, cin: int, cout: int, deformable: bool):
        super().__init__()
        if deformable:
            self.conv1: nn.Module = DeformConv3x3(cin, cout)
            self.conv2: nn.Module = DeformConv3x3(cout, cout)
        else:
            self.conv1 = conv3x3(cin, cout)
            self.conv2 = conv3x3(cout, cout)
        self.bn1 = nn.BatchNorm2d(cout)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = nn.Conv2d(cin, cout, 1, bias=True)

    def forward(self, x: Tensor) -> Tensor:
        out = F.selu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return F.selu(out + self.downsample(x))


class SDDH(nn.Module):
    """Sparse deformable descriptor head (paper Sec. III-D): a KxK patch of the feature map
    at each keypoint predicts M offsets (conv KxK -> SELU -> conv 1x1), the normalized
    feature map is sampled bilinearly at keypoint + offset, each sample goes through a shared
    1x1 conv + SELU, and sample p is projected by its own CxD matrix agg_weights[p]; the sum
    is L2-normalized."""

    def __init__(self, dim: int, k: int, m: int):
        super().__init__()
        self.k = k
        self.m = m
        self.offset_conv = nn.Sequential(
            nn.Conv2d(dim, 2 * m, k, 1, 0, bias=True), nn.SELU(),
            nn.Conv2d(2 * m, 2 * m, 1, 1, 0, bias=True))
        self.sf_conv = nn.Conv2d(dim, dim, 1, 1, 0, bias=False)
        self.agg_weights = nn.Parameter(torch.zeros(m, dim, dim))

    def offsets(self, patches: Tensor, max_offset: float) -> Tensor:
        """patches [N, C, K*K] (row-major taps) -> offsets [N, M, 2] (dx, dy) in pixels."""
        n = patches.shape[0]
        conv0 = self.offset_conv[0]
        conv2 = self.offset_conv[2]
        w0 = conv0.weight.reshape(conv0.out_channels, -1)           # [2M, C*K*K]
        hid = F.selu(F.linear(patches.reshape(n, patches.shape[1] * patches.shape[2]), w0, conv0.bias))
        off = F.linear(hid, conv2.weight.reshape(conv2.out_channels, -1), conv2.bias)
        off = off.clamp(-max_offset, max_offset)
        return off.view(n, 2, self.m).permute(0, 2, 1)

    def aggregate(self, samples: Tensor) -> Tensor:
        """samples [N, C, M] features at the deformed positions -> descriptors [N, D]."""
        n, c = samples.shape[0], samples.shape[1]
        wsf = self.sf_conv.weight.reshape(c, c)
        f = F.selu(torch.matmul(wsf, samples))                       # [N, C, M]
        agg = self.agg_weights.permute(1, 0, 2).reshape(c * self.m, -1)  # row c*M+p
        d = torch.matmul(f.reshape(n, c * self.m), agg)
        return F.normalize(d, p=2.0, dim=1)


def simple_nms(scores: Tensor, radius: int) -> Tensor:
    """Max-pool NMS with two rounds of suppression-aware re-detection (as in SuperPoint /
    ALIKE): a pixel survives if it is the maximum of its (2r+1)^2 window, or becomes one
    after removing the windows of already accepted maxima."""
    ks = 2 * radius + 1
    zeros = torch.zeros_like(scores)
    max_mask = scores == F.max_pool2d(scores, ks, 1, radius)
    for _ in range(2):
        supp = F.max_pool2d(max_mask.float(), ks, 1, radius) > 0
        supp_scores = torch.where(supp, zeros, scores)
        new_max = supp_scores == F.max_pool2d(supp_scores, ks, 1, radius)
        max_mask = max_mask | (new_max & (~supp))
    return torch.where(max_mask, scores, zeros)


def check_input(image: Tensor, top_k: int) -> None:
    """Clear errors for inputs the C++ side might pass by mistake."""
    if image.dim() != 4 or image.shape[0] != 1 or (image.shape[1] != 1 and image.shape[1] != 3):
        raise ValueError("ALIKED: image must be [1,1,H,W] (gray) or [1,3,H,W], got "
                         + str(image.shape))
    if image.shape[2] < 8 or image.shape[3] < 8:
        raise ValueError("ALIKED: image must be at least 8x8 pixels, got " + str(image.shape))
    if image.dtype != torch.float32:
        raise ValueError("ALIKED: image must be float32 in [0, 1]")
    if top_k < 0:
        raise ValueError("ALIKED: top_k must be >= 0, got " + str(top_k))


class ALIKED(nn.Module):
    def __init__(self, variant: str = "n16"):
        super().__init__()
        if variant not in CONFIGS:
            raise ValueError("unknown ALIKED variant '%s' (one of %s)" % (variant, sorted(CONFIGS)))
        c1, c2, c3, c4, dim, k, m = CONFIGS[variant]
        self.dim = dim
        self.rad = DKD_RADIUS
        self.temperature = DKD_TEMPERATURE
        self.block1 = ConvBlock(3, c1)
        self.block2 = ResBlock(c1, c2, False)
        self.block3 = ResBlock(c2, c3, True)
        self.block4 = ResBlock(c3, c4, True)
        self.conv1 = conv1x1(c1, dim // 4)
        self.conv2 = conv1x1(c2, dim // 4)
        self.conv3 = conv1x1(c3, dim // 4)
        self.conv4 = conv1x1(c4, dim // 4)
        self.score_head = nn.Sequential(
            conv1x1(dim, 8), nn.SELU(), conv3x3(8, 4), nn.SELU(),
            conv3x3(4, 4), nn.SELU(), conv3x3(4, 1))
        self.desc_head = SDDH(dim, k, m)

    # ------------------------------------------------------------------ backbone
    def pad_amounts(self, h: int, w: int) -> List[int]:
        """Replicate padding to multiples of 32, split as evenly as possible (left/top get
        the smaller half), as the authors' InputPadder does: [left, right, top, bottom]."""
        ph = (32 - h % 32) % 32
        pw = (32 - w % 32) % 32
        return [pw // 2, pw - pw // 2, ph // 2, ph - ph // 2]

    def backbone(self, image: Tensor) -> Tuple[Tensor, Tensor, Tensor, Tensor, List[int]]:
        """image [1,1|3,H,W] -> the four reduced scale maps x1..x4 (dim/4 channels each, after
        SELU) of the padded image, and the padding."""
        if image.shape[1] == 1:
            image = image.expand(-1, 3, -1, -1)
        pad = self.pad_amounts(image.shape[2], image.shape[3])
        image = F.pad(image, pad, mode="replicate")
        x1 = self.block1(image)
        x2 = self.block2(F.avg_pool2d(x1, 2, 2))
        x3 = self.block3(F.avg_pool2d(x2, 4, 4))
        x4 = self.block4(F.avg_pool2d(x3, 4, 4))
        return (F.selu(self.conv1(x1)), F.selu(self.conv2(x2)), F.selu(self.conv3(x3)),
                F.selu(self.conv4(x4)), pad)

    def _up(self, x: Tensor, h: int, w: int) -> Tensor:
        return F.interpolate(x, size=[h, w], mode="bilinear", align_corners=True)

    def score_map_from_scales(self, x1: Tensor, x2: Tensor, x3: Tensor, x4: Tensor,
                              pad: List[int]) -> Tensor:
        """Score head with its first (1x1, linear) layer applied before the upsampling:
        W [x1, up(x2), up(x3), up(x4)] = W1 x1 + up(W2 x2) + up(W3 x3) + up(W4 x4)."""
        hp, wp = x1.shape[2], x1.shape[3]
        q = self.dim // 4
        conv0 = self.score_head[0]
        wt = conv0.weight
        s = F.conv2d(x1, wt[:, 0:q])
        s = s + self._up(F.conv2d(x2, wt[:, q:2 * q]), hp, wp)
        s = s + self._up(F.conv2d(x3, wt[:, 2 * q:3 * q]), hp, wp)
        s = s + self._up(F.conv2d(x4, wt[:, 3 * q:4 * q]), hp, wp)
        s = self.score_head[6](F.selu(self.score_head[4](F.selu(self.score_head[2](F.selu(s))))))
        s = torch.sigmoid(s)
        return s[:, :, pad[2]:hp - pad[3], pad[0]:wp - pad[1]]

    @torch.jit.export
    def dense_maps(self, image: Tensor) -> Tuple[Tensor, Tensor]:
        """The paper's dense outputs: (feature_map [1,dim,H,W] L2-normalized per pixel,
        score_map [1,1,H,W]), both cropped back to the input size."""
        x1, x2, x3, x4, pad = self.backbone(image)
        hp, wp = x1.shape[2], x1.shape[3]
        feats = torch.cat([x1, self._up(x2, hp, wp), self._up(x3, hp, wp), self._up(x4, hp, wp)], 1)
        score = torch.sigmoid(self.score_head(feats))
        feats = F.normalize(feats, p=2.0, dim=1)
        return (feats[:, :, pad[2]:hp - pad[3], pad[0]:wp - pad[1]],
                score[:, :, pad[2]:hp - pad[3], pad[0]:wp - pad[1]])

    # ------------------------------------------------------------------ sparse features
    def features_at(self, x1: Tensor, x2: Tensor, x3: Tensor, x4: Tensor, pad: List[int],
                    u: Tensor, v: Tensor) -> Tensor:
        """Normalized dense-feature vectors at integer pixels (u, v) of the cropped image
        (any shape S) -> [C, S]; pixels outside the cropped image give zero (SDDH and
        grid_sample treat the feature map as zero-padded)."""
        hp, wp = x1.shape[2], x1.shape[3]
        h, w = hp - pad[2] - pad[3], wp - pad[0] - pad[1]
        inside = (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
        uu = u.clamp(0, w - 1) + pad[0]
        vv = v.clamp(0, h - 1) + pad[2]
        shape = u.shape
        parts: List[Tensor] = [x1[0].reshape(x1.shape[1], -1)[:, (vv * wp + uu).reshape(-1)]]
        pxf = uu.reshape(1, 1, -1).to(x1.dtype)
        pyf = vv.reshape(1, 1, -1).to(x1.dtype)
        for xs in [x2, x3, x4]:
            # align_corners upsampling: padded pixel X reads source coordinate X*(w_s-1)/(wp-1)
            sx = pxf * ((xs.shape[3] - 1) / max(wp - 1, 1))
            sy = pyf * ((xs.shape[2] - 1) / max(hp - 1, 1))
            parts.append(bilinear_zero(xs, sx, sy)[0, :, 0])
        f = F.normalize(torch.cat(parts, 0), p=2.0, dim=0)
        f = f * inside.reshape(1, -1).to(f.dtype)
        return f.reshape([f.shape[0]] + list(shape))

    def describe(self, x1: Tensor, x2: Tensor, x3: Tensor, x4: Tensor, pad: List[int],
                 kp: Tensor) -> Tensor:
        """SDDH descriptors [N, dim] at keypoints kp [N, 2] (x, y pixels)."""
        hp, wp = x1.shape[2], x1.shape[3]
        h, w = hp - pad[2] - pad[3], wp - pad[0] - pad[1]
        n = kp.shape[0]
        kk = self.desc_head.k
        r = kk // 2
        ki = kp.long()   # truncation, as the reference (keypoints are >= 0)
        t = torch.arange(kk, device=kp.device) - r
        pu = ki[:, 0].view(n, 1, 1) + t.view(1, 1, kk)
        pv = ki[:, 1].view(n, 1, 1) + t.view(1, kk, 1)
        patches = self.features_at(x1, x2, x3, x4, pad, pu.expand(n, kk, kk), pv.expand(n, kk, kk))
        patches = patches.permute(1, 0, 2, 3).reshape(n, self.dim, kk * kk)  # [N, C, K*K]
        off = self.desc_head.offsets(patches, float(max(h, w)) / 4.0)  # [N, M, 2]
        # grid_sample(align_corners=True) coordinates, computed as the reference does
        wh = torch.tensor([w - 1, h - 1], dtype=kp.dtype, device=kp.device)
        g = 2.0 * (kp.unsqueeze(1) + off) / wh - 1.0
        p = (g + 1.0) / 2.0 * wh                                       # [N, M, 2]
        p0 = torch.floor(p)
        fr = p - p0
        p0i = p0.long()
        u0, v0 = p0i[..., 0], p0i[..., 1]
        uc = torch.stack([u0, u0 + 1, u0, u0 + 1], 0)                  # [4, N, M]
        vc = torch.stack([v0, v0, v0 + 1, v0 + 1], 0)
        fx, fy = fr[..., 0], fr[..., 1]
        wc = torch.stack([(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy], 0)
        corners = self.features_at(x1, x2, x3, x4, pad, uc, vc)        # [C, 4, N, M]
        samples = (corners * wc.unsqueeze(0)).sum(1).permute(1, 0, 2)  # [N, C, M]
        return self.desc_head.aggregate(samples)

    # ------------------------------------------------------------------ detection (DKD)
    def select(self, score_map: Tensor, top_k: int, score_threshold: float) -> Tensor:
        """NMS (5x5), border removal, then the indices (into the flattened map) of the
        top_k strongest maxima above score_threshold, strongest first (paper Sec. III-C)."""
        h, w = score_map.shape[2], score_map.shape[3]
        rad = self.rad
        nms = simple_nms(score_map, rad)
        nms[:, :, :rad, :] = 0.0
        nms[:, :, :, :rad] = 0.0
        nms[:, :, h - rad:, :] = 0.0
        nms[:, :, :, w - rad:] = 0.0
        flat = nms.reshape(-1)
        cand = torch.nonzero(flat > score_threshold).reshape(-1)
        k = min(top_k, int(cand.shape[0]))
        best = torch.topk(flat[cand], k).indices
        return cand[best]

    def refine(self, score_map: Tensor, idx: Tensor) -> Tuple[Tensor, Tensor]:
        """Soft-argmax in the 5x5 window (temperature 0.1) around each selected maximum;
        score = bilinear score map value at the refined position. -> (kp [N,2] px, scores [N])."""
        h, w = score_map.shape[2], score_map.shape[3]
        rad = self.rad
        ks = 2 * rad + 1
        padded = F.pad(score_map, [rad, rad, rad, rad]).reshape(-1)
        x = idx % w
        y = torch.div(idx, w, rounding_mode="floor")
        t = torch.arange(ks, device=idx.device)
        dy = t.view(ks, 1).expand(ks, ks).reshape(-1)
        dx = t.view(1, ks).expand(ks, ks).reshape(-1)
        pidx = (y.view(-1, 1) + dy.view(1, -1)) * (w + 2 * rad) + (x.view(-1, 1) + dx.view(1, -1))
        patch = padded[pidx]                                            # [N, 25]
        e = ((patch - patch.max(dim=1, keepdim=True).values) / self.temperature).exp()
        grid = torch.stack([dx, dy], 1).to(score_map.dtype) - float(rad)  # [25, 2] (dx, dy)
        res = torch.matmul(e, grid) / e.sum(dim=1, keepdim=True)
        kp = torch.stack([x, y], 1).to(score_map.dtype) + res
        # the reference goes through [-1, 1] coordinates; keep its rounding
        wh = torch.tensor([w - 1, h - 1], dtype=kp.dtype, device=kp.device)
        kn = kp / wh * 2.0 - 1.0
        kp = (kn / 2.0 + 0.5) * wh
        sc = F.grid_sample(score_map, kn.view(1, 1, -1, 2), mode="bilinear",
                           align_corners=True)[0, 0, 0]
        return kp, sc

    def forward(self, image: Tensor, top_k: int, score_threshold: float
                ) -> Tuple[Tensor, Tensor, Tensor, Tensor]:
        """image [1,1,H,W] gray in [0,1] (or [1,3,H,W]) -> (keypoints [N,2] (x,y) px,
        scores [N], descriptors [N,dim] L2-normalized, score_map [1,1,H,W]); N <= top_k,
        sorted by score descending."""
        check_input(image, top_k)
        x1, x2, x3, x4, pad = self.backbone(image)
        score_map = self.score_map_from_scales(x1, x2, x3, x4, pad)
        idx = self.select(score_map, top_k, score_threshold)
        kp, sc = self.refine(score_map, idx)
        order = torch.sort(sc, descending=True).indices
        kp = kp[order]
        sc = sc[order]
        desc = self.describe(x1, x2, x3, x4, pad, kp)
        return kp, sc, desc, score_map


class ALIKEDFixedK(nn.Module):
    """ONNX-friendly wrapper: fixed top_k, no threshold (the consumer filters by score), no
    data-dependent shapes. Same outputs as ALIKED.forward(image, top_k, 0) when the map has
    at least top_k maxima."""

    def __init__(self, model: ALIKED, top_k: int):
        super().__init__()
        self.model = model
        self.top_k = top_k

    def forward(self, image: Tensor) -> Tuple[Tensor, Tensor, Tensor, Tensor]:
        m = self.model
        x1, x2, x3, x4, pad = m.backbone(image)
        score_map = m.score_map_from_scales(x1, x2, x3, x4, pad)
        h, w = score_map.shape[2], score_map.shape[3]
        rad = m.rad
        nms = simple_nms(score_map, rad)
        keep = torch.zeros_like(nms)
        keep[:, :, rad:h - rad, rad:w - rad] = 1.0
        idx = torch.topk((nms * keep).reshape(-1), self.top_k).indices
        kp, sc = m.refine(score_map, idx)
        order = torch.sort(sc, descending=True).indices
        kp = kp[order]
        sc = sc[order]
        return kp, sc, m.describe(x1, x2, x3, x4, pad, kp), score_map


def load(variant: str, weights_path: str) -> ALIKED:
    """Builds the variant and loads the authors' state dict strictly; eval mode."""
    model = ALIKED(variant)
    state = torch.load(weights_path, map_location="cpu")
    model.load_state_dict(state, strict=True)
    return model.eval()
