"""LightGlue (Lindenberger, Sarlin, Pollefeys, "LightGlue: Local Feature Matching at Light Speed",
ICCV 2023), our own definition, with the module names of the official state dicts
(cvg/LightGlue) so the released weights load, and LighterGlue (the XFeat authors' 64-d/96-wide
variant) loaded from ../shared/models/xfeat/lighterglue_L3.onnx.

Per paper Sec. 3: input projection of descriptors; rotary positional encoding of normalised
keypoints (learned Fourier features, Eq. 3); L layers of self-attention (with rotary encoding)
and cross-attention, each followed by an MLP on [state, message] (Eq. 1-2); after each layer but
the last, a token confidence (Eq. 8) decides an early exit (adaptive depth: stop when more than
depth_confidence of the points are confident, Eq. 9) and, with the matchability of that layer,
which points are pruned (adaptive width: drop confident unmatchable points); the assignment is
the log double softmax of the similarity plus log-sigmoid matchabilities (Eq. 4-6), matches are
mutual argmaxes with exp(score) > filter_threshold.

Keypoints are normalised inside, as the trained weights expect: (kpt - size/2) / (max(size)/2).
"""
from typing import List, Optional, Tuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

# name -> (input_dim, descriptor_dim, n_layers, num_heads)
LAYOUTS = {
    'lighterglue': (64, 96, 3, 1),  # the L3 ONNX graph (first 3 of 6 layers, deep-supervised)
    'superpoint': (256, 256, 9, 4),
    'disk': (128, 256, 9, 4),
    'aliked': (128, 256, 9, 4),
}


def rotate_half(x: torch.Tensor) -> torch.Tensor:
    """Pairs (x1, x2) -> (-x2, x1) along the last axis (rotary encoding)."""
    shape = list(x.shape)
    x = x.reshape(shape[:-1] + [shape[-1] // 2, 2])
    return torch.stack((-x[..., 1], x[..., 0]), dim=-1).reshape(shape)


def apply_rotary(freqs: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    return t * freqs[0] + rotate_half(t) * freqs[1]


class LearnableFourierPositionalEncoding(nn.Module):
    """Eq. 3: cos/sin of a learned projection Wr of the 2-D position, each repeated twice."""

    def __init__(self, m: int, head_dim: int):
        super().__init__()
        self.Wr = nn.Linear(m, head_dim // 2, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = self.Wr(x)  # [B, N, hd/2]
        b, n, h = p.shape
        p = torch.stack([p, p], dim=-1).reshape(b, n, 2 * h)  # each frequency twice (interleaved)
        return torch.stack([torch.cos(p), torch.sin(p)], 0).unsqueeze(2)  # [2, B, 1, N, hd]


def _ffn(dim: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(2 * dim, 2 * dim), nn.LayerNorm(2 * dim, elementwise_affine=True),
                         nn.GELU(), nn.Linear(2 * dim, dim))


def attention(q: torch.Tensor, k: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    s = q.shape[-1] ** -0.5
    return torch.softmax(torch.matmul(q, k.transpose(2, 3)) * s, dim=-1).matmul(v)


class SelfBlock(nn.Module):
    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.heads = heads
        self.Wqkv = nn.Linear(dim, 3 * dim)
        self.out_proj = nn.Linear(dim, dim)
        self.ffn = _ffn(dim)

    def forward(self, x: torch.Tensor, enc: torch.Tensor) -> torch.Tensor:
        b, n, d = x.shape
        qkv = self.Wqkv(x).reshape(b, n, self.heads, d // self.heads, 3).transpose(1, 2)
        q = apply_rotary(enc, qkv[..., 0])
        k = apply_rotary(enc, qkv[..., 1])
        ctx = attention(q, k, qkv[..., 2])
        msg = self.out_proj(ctx.transpose(1, 2).reshape(b, n, d))
        return x + self.ffn(torch.cat([x, msg], -1))


class CrossBlock(nn.Module):
    """Bidirectional cross-attention: one similarity matrix, softmax along both axes."""

    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.heads = heads
        self.to_qk = nn.Linear(dim, dim)
        self.to_v = nn.Linear(dim, dim)
        self.to_out = nn.Linear(dim, dim)
        self.ffn = _ffn(dim)

    def _split(self, t: torch.Tensor) -> torch.Tensor:
        b, n, d = t.shape
        return t.reshape(b, n, self.heads, d // self.heads).transpose(1, 2)

    def forward(self, x0: torch.Tensor, x1: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        qk0, qk1 = self._split(self.to_qk(x0)), self._split(self.to_qk(x1))
        v0, v1 = self._split(self.to_v(x0)), self._split(self.to_v(x1))
        s = qk0.shape[-1] ** -0.5
        sim = torch.matmul(qk0, qk1.transpose(2, 3)) * s
        m0 = torch.softmax(sim, dim=-1).matmul(v1)
        m1 = torch.softmax(sim.transpose(2, 3), dim=-1).matmul(v0)
        b, n0, d = x0.shape
        n1 = x1.shape[1]
        m0 = self.to_out(m0.transpose(1, 2).reshape(b, n0, d))
        m1 = self.to_out(m1.transpose(1, 2).reshape(b, n1, d))
        return x0 + self.ffn(torch.cat([x0, m0], -1)), x1 + self.ffn(torch.cat([x1, m1], -1))


class TransformerLayer(nn.Module):
    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.self_attn = SelfBlock(dim, heads)
        self.cross_attn = CrossBlock(dim, heads)

    def forward(self, d0: torch.Tensor, d1: torch.Tensor, e0: torch.Tensor, e1: torch.Tensor
                ) -> Tuple[torch.Tensor, torch.Tensor]:
        return self.cross_attn(self.self_attn(d0, e0), self.self_attn(d1, e1))


def sigmoid_log_double_softmax(sim: torch.Tensor, z0: torch.Tensor, z1: torch.Tensor) -> torch.Tensor:
    """Eq. 4-6: [B, N+1, M+1] log assignment; the last row/column are the unmatched scores."""
    b, m, n = sim.shape
    certainties = F.logsigmoid(z0) + F.logsigmoid(z1).transpose(1, 2)
    scores0 = F.log_softmax(sim, 2)
    scores1 = F.log_softmax(sim.transpose(1, 2), 2).transpose(1, 2)
    scores = sim.new_zeros((b, m + 1, n + 1))
    scores[:, :m, :n] = scores0 + scores1 + certainties
    scores[:, :-1, -1] = F.logsigmoid(-z0[:, :, 0])
    scores[:, -1, :-1] = F.logsigmoid(-z1[:, :, 0])
    return scores


class MatchAssignment(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.matchability = nn.Linear(dim, 1, bias=True)
        self.final_proj = nn.Linear(dim, dim, bias=True)

    def forward(self, d0: torch.Tensor, d1: torch.Tensor) -> torch.Tensor:
        m0, m1 = self.final_proj(d0), self.final_proj(d1)
        s = m0.shape[-1] ** 0.25
        sim = torch.matmul(m0 / s, (m1 / s).transpose(1, 2))
        return sigmoid_log_double_softmax(sim, self.matchability(d0), self.matchability(d1))

    def get_matchability(self, d: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.matchability(d))[:, :, 0]


class TokenConfidence(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.token = nn.Sequential(nn.Linear(dim, 1), nn.Sigmoid())

    def forward(self, d0: torch.Tensor, d1: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        return self.token(d0.detach())[:, :, 0], self.token(d1.detach())[:, :, 0]


def filter_matches(scores: torch.Tensor, th: float
                   ) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Mutual argmax of the [1, N+1, M+1] log assignment with exp(score) > th ->
    (i0 [K], i1 [K], scores [K]), ascending i0."""
    s = scores[0, :-1, :-1]
    if s.shape[0] == 0 or s.shape[1] == 0:
        e = torch.zeros(0, dtype=torch.long, device=s.device)
        return e, e, torch.zeros(0, dtype=s.dtype, device=s.device)
    max0, m0 = s.max(1)
    m1 = s.max(0)[1]
    i0 = torch.arange(s.shape[0], device=s.device)
    mutual = m1[m0] == i0
    mscore = torch.exp(max0)
    valid = mutual & (mscore > th)
    return i0[valid], m0[valid], mscore[valid]


def normalize_keypoints(kpts: torch.Tensor, size: torch.Tensor) -> torch.Tensor:
    """Pixels -> roughly [-1, 1]: (kpt - size/2) / (max(size)/2), size = (w, h)."""
    size = size.to(kpts)
    return (kpts - size / 2) / (size.max() / 2)


class LightGlue(nn.Module):
    """Matcher: forward(kpts0 [N,2] px, kpts1 [M,2] px, desc0 [N,D], desc1 [M,D], image_size [2]
    (w, h), depth_confidence, width_confidence, filter_threshold) -> (matches [K,2] int64,
    scores [K], layers_used [] int64). A confidence <= 0 disables that adaptivity; so does
    adaptive=False (weights without the intermediate heads, e.g. the L3 LighterGlue graph)."""

    def __init__(self, input_dim: int = 256, descriptor_dim: int = 256, n_layers: int = 9,
                 num_heads: int = 4):
        super().__init__()
        self.input_dim, self.descriptor_dim, self.n_layers = input_dim, descriptor_dim, n_layers
        self.input_proj = nn.Linear(input_dim, descriptor_dim) if input_dim != descriptor_dim \
            else nn.Identity()
        self.posenc = LearnableFourierPositionalEncoding(2, descriptor_dim // num_heads)
        self.transformers = nn.ModuleList([TransformerLayer(descriptor_dim, num_heads)
                                           for _ in range(n_layers)])
        self.log_assignment = nn.ModuleList([MatchAssignment(descriptor_dim) for _ in range(n_layers)])
        self.token_confidence = nn.ModuleList([TokenConfidence(descriptor_dim)
                                               for _ in range(n_layers - 1)])
        # Eq. 9 thresholds, decaying with depth; not in the released state dicts.
        th = [float(np.clip(0.8 + 0.1 * np.exp(-4.0 * i / n_layers), 0, 1)) for i in range(n_layers)]
        self.register_buffer('confidence_thresholds', torch.tensor(th), persistent=False)
        self.adaptive = True

    # TorchScript cannot index a ModuleList with a variable: these select layer i by a loop.
    def _assign(self, i: int, d0: torch.Tensor, d1: torch.Tensor) -> torch.Tensor:
        out = torch.zeros(0)
        for j, la in enumerate(self.log_assignment):
            if j == i:
                out = la(d0, d1)
        return out

    def _matchability(self, i: int, d: torch.Tensor) -> torch.Tensor:
        out = torch.zeros(0)
        for j, la in enumerate(self.log_assignment):
            if j == i:
                out = la.get_matchability(d)
        return out

    def _token(self, i: int, d0: torch.Tensor, d1: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        out = (torch.zeros(0), torch.zeros(0))
        for j, tc in enumerate(self.token_confidence):
            if j == i:
                out = tc(d0, d1)
        return out

    def forward(self, kpts0: torch.Tensor, kpts1: torch.Tensor, desc0: torch.Tensor,
                desc1: torch.Tensor, image_size: torch.Tensor, depth_confidence: float,
                width_confidence: float, filter_threshold: float
                ) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        n, m = kpts0.shape[0], kpts1.shape[0]
        if kpts0.dim() != 2 or kpts0.shape[1] != 2 or kpts1.dim() != 2 or kpts1.shape[1] != 2:
            raise ValueError('LightGlue: keypoints must be [N,2]')
        if desc0.shape[0] != n or desc1.shape[0] != m or desc0.shape[1] != self.input_dim \
                or desc1.shape[1] != self.input_dim:
            raise ValueError('LightGlue: descriptors must be [N,%d] matching the keypoints' % self.input_dim)
        empty = (torch.zeros((0, 2), dtype=torch.long, device=kpts0.device),
                 torch.zeros(0, dtype=torch.float32, device=kpts0.device),
                 torch.tensor(0, dtype=torch.long))
        if n == 0 or m == 0:
            return empty
        k0 = normalize_keypoints(kpts0, image_size)[None]
        k1 = normalize_keypoints(kpts1, image_size)[None]
        d0, d1 = self.input_proj(desc0[None]), self.input_proj(desc1[None])
        e0, e1 = self.posenc(k0), self.posenc(k1)
        early = self.adaptive and depth_confidence > 0
        prune = self.adaptive and width_confidence > 0
        ind0 = torch.arange(n, device=kpts0.device)
        ind1 = torch.arange(m, device=kpts0.device)
        done = False
        last = 0
        for i, layer in enumerate(self.transformers):
            if not done:
                d0, d1 = layer(d0, d1, e0, e1)
                last = i
                if i < self.n_layers - 1:
                    t0, t1 = torch.zeros(0), torch.zeros(0)
                    th = float(self.confidence_thresholds[i])
                    if early:
                        t0, t1 = self._token(i, d0, d1)
                        # Eq. 9: exit when the share of confident points exceeds depth_confidence.
                        unsure = (t0 < th).sum() + (t1 < th).sum()
                        if 1.0 - float(unsure) / float(n + m) > depth_confidence:
                            done = True
                    if prune and not done:
                        # Drop points that are confidently unmatchable (paper Sec. 3.3, width).
                        keep0 = self._matchability(i, d0)[0] > 1.0 - width_confidence
                        keep1 = self._matchability(i, d1)[0] > 1.0 - width_confidence
                        if early:
                            keep0 = keep0 | (t0[0] <= th)
                            keep1 = keep1 | (t1[0] <= th)
                        k0i, k1i = torch.nonzero(keep0)[:, 0], torch.nonzero(keep1)[:, 0]
                        ind0, ind1 = ind0[k0i], ind1[k1i]
                        d0, d1 = d0[:, k0i], d1[:, k1i]
                        e0, e1 = e0[:, :, :, k0i], e1[:, :, :, k1i]
                        if d0.shape[1] == 0 or d1.shape[1] == 0:
                            done = True
        if d0.shape[1] == 0 or d1.shape[1] == 0:
            return empty[0], empty[1], torch.tensor(last + 1, dtype=torch.long)
        scores = self._assign(last, d0, d1)
        i0, i1, s = filter_matches(scores, filter_threshold)
        matches = torch.stack([ind0[i0], ind1[i1]], dim=1)
        return matches, s, torch.tensor(last + 1, dtype=torch.long)


def make(layout: str) -> LightGlue:
    if layout not in LAYOUTS:
        raise ValueError('LightGlue: unknown layout %r (one of %s)' % (layout, sorted(LAYOUTS)))
    return LightGlue(*LAYOUTS[layout])


# ---------------------------------------------------------------- weights
def official_key(k: str) -> str:
    """Renames keys of the released .pth files (old 'self_attn.{i}.' / 'cross_attn.{i}.' layout,
    optional 'matcher.' prefix) to the module names ('transformers.{i}.self_attn.')."""
    k = k[len('matcher.'):] if k.startswith('matcher.') else k
    for blk in ('self_attn', 'cross_attn'):
        if k.startswith(blk + '.') and k.split('.')[1].isdigit():
            parts = k.split('.')
            k = '.'.join(['transformers', parts[1], blk] + parts[2:])
    return k


def load_state_dict_official(model: LightGlue, sd: dict) -> LightGlue:
    """Loads an official LightGlue state dict strictly (after renaming; the optional
    'confidence_thresholds' buffer is ignored), with a clear error naming missing/unexpected keys."""
    sd = {official_key(k): v for k, v in sd.items() if k != 'confidence_thresholds'}
    own = model.state_dict()
    missing = sorted(set(own) - set(sd))
    unexpected = sorted(set(sd) - set(own))
    if missing or unexpected:
        raise KeyError('LightGlue: state dict mismatch: missing %s, unexpected %s' % (missing[:8], unexpected[:8]))
    for k, v in sd.items():
        if tuple(v.shape) != tuple(own[k].shape):
            raise ValueError('LightGlue: %s has shape %s, expected %s' % (k, tuple(v.shape), tuple(own[k].shape)))
    model.load_state_dict(sd, strict=True)
    return model


def _onnx_module_path(node_output: str) -> str:
    """'/net/transformers.0/self_attn/ffn/ffn.0_1/MatMul_output_0' -> 'transformers.0.self_attn.ffn.0'
    (the '_1' suffixes name the second call of a shared module)."""
    import re
    parts = [re.sub(r'_\d+$', '', p) for p in node_output.strip('/').split('/')[1:-1]]
    path: List[str] = []
    for p in parts:
        if path and p.startswith(path[-1] + '.'):
            path[-1] = p
        else:
            path.append(p)
    return '.'.join(path)


def lighterglue_from_onnx(onnx_path: str, heads_path: Optional[str] = None) -> LightGlue:
    """LighterGlue (64 -> 96, 3 layers, 1 head) from the L3 ONNX graph, by following its nodes:
    MatMul weights are the transposed Linear weights of the module named by the node; named
    initializers ('net.<key>') are biases and LayerNorm parameters. Asserts every float weight
    initializer is used exactly once (shared modules map to the same parameter) and shapes match.
    The graph has no token confidences nor intermediate matchability heads, so the model is
    returned with adaptive=False (fixed depth 3, no pruning), unless heads_path names the heads
    trained by train_lighterglue_heads.py (then adaptive depth and width are on)."""
    import onnx
    from onnx import numpy_helper
    g = onnx.load(onnx_path).graph
    inits = {i.name: numpy_helper.to_array(i) for i in g.initializer}
    model = make('lighterglue')
    params = dict(model.named_parameters())
    assigned = {}  # param key -> initializer name

    def put(key: str, iname: str, arr: np.ndarray):
        if key not in params:
            raise KeyError('LighterGlue: ONNX weight %s maps to unknown parameter %s' % (iname, key))
        if key in assigned:
            if assigned[key] != iname:
                raise KeyError('LighterGlue: %s assigned from %s and %s' % (key, assigned[key], iname))
            return
        if tuple(arr.shape) != tuple(params[key].shape):
            raise ValueError('LighterGlue: %s shape %s != %s' % (iname, arr.shape, tuple(params[key].shape)))
        with torch.no_grad():
            params[key].copy_(torch.from_numpy(np.array(arr, dtype=np.float32)))
        assigned[key] = iname

    for node in g.node:
        for iname in node.input:
            if iname not in inits:
                continue
            if iname.startswith('net.'):
                put(iname[len('net.'):], iname, inits[iname])
            elif node.op_type == 'MatMul' and iname.startswith('onnx::MatMul'):
                put(_onnx_module_path(node.output[0]) + '.weight', iname, inits[iname].T)
    weights = {k for k in inits if k.startswith(('net.', 'onnx::MatMul'))}
    unused = sorted(weights - set(assigned.values()))
    if unused:
        raise KeyError('LighterGlue: ONNX weights not used: %s' % unused)
    if len(set(assigned.values())) != len(assigned):
        raise KeyError('LighterGlue: an ONNX weight was used for two parameters')
    absent = sorted(set(params) - set(assigned))
    expected_absent = all(k.startswith('token_confidence.') or
                          (k.startswith('log_assignment.') and not k.startswith('log_assignment.%d.' % (model.n_layers - 1)))
                          for k in absent)
    if not expected_absent:
        raise KeyError('LighterGlue: parameters without ONNX weights: %s' % absent)
    model.adaptive = False
    if heads_path is not None:
        heads = torch.load(heads_path, map_location='cpu')
        if sorted(heads) != absent:
            raise KeyError('LighterGlue: %s holds %s, expected exactly %s' % (heads_path, sorted(heads), absent))
        with torch.no_grad():
            for k, v in heads.items():
                if tuple(v.shape) != tuple(params[k].shape):
                    raise ValueError('LighterGlue: head %s has shape %s, expected %s'
                                     % (k, tuple(v.shape), tuple(params[k].shape)))
                params[k].copy_(v)
        model.adaptive = True
    return model.eval()


class LightGlueOnnx(nn.Module):
    """ONNX export wrapper: fixed depth (adaptivity off), fixed filter threshold."""

    def __init__(self, model: LightGlue, filter_threshold: float = 0.1):
        super().__init__()
        self.model, self.filter_threshold = model, filter_threshold

    def forward(self, kpts0, kpts1, desc0, desc1, image_size):
        m, s, _ = self.model(kpts0, kpts1, desc0, desc1, image_size, -1.0, -1.0, self.filter_threshold)
        return m, s
