"""Trains the adaptive-depth/width heads that the shipped LighterGlue L3 graph lacks.

    python3 tools/models/train_lighterglue_heads.py --out DIR     (writes DIR/lighterglue-xfeat-heads.pt)
        [--onnx ../shared/models/xfeat/lighterglue_L3.onnx] [--xfeat ../shared/models/xfeat/xfeat_1024_640x360.onnx]
        [--data ../shared/data/euroc_v101_micro/mav0] [--steps 150] [--batch 8] [--frames N] [--seed 0]

The graph holds the real weights of the three transformer layers and of the last layer's match
assignment only. LightGlue's early exit (paper Sec. 3.3, Eq. 8-9) and point pruning need, for
every layer l but the last, a token-confidence classifier and a match-assignment head (its
matchability drives the pruning; its assignment gives the matches when the network exits at l).
They are learned here on top of the frozen real network, on XFeat features of real EuRoC images
(odd frames of the micro slice; XFeat's top-k keypoints and the tracker's grid-spread ones; held
out and reported: the slice's even frames, near-identical views of the same static scene, and
pairs of other real scenes, TUM RGB-D and KITTI frames from ../shared/data/photos), with the network's own
final-layer output as the target, which is what those heads estimate:
  * assignment head l (final_proj + matchability, warm-started from the last layer's): the
    log-likelihood of the final layer's matches and of its unmatched points (LightGlue's loss,
    Eq. 10, with the final prediction in place of the ground truth);
  * token confidence l (Linear + sigmoid): binary cross-entropy of "this point's match at layer
    l (mutual, score > 0.1, or none) equals the final layer's" (the definition of Sec. 3.3).
The transformer weights are not touched. Deterministic for a given seed (one thread).
Writes a state dict with keys log_assignment.{0,1}.* and token_confidence.{0,1}.*, and prints
the held-out agreement.
"""
import argparse
import os
import sys
from typing import List, Tuple

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lightglue  # noqa: E402
import model_io  # noqa: E402
import xfeat  # noqa: E402

FILTER = 0.1  # the matcher's default filter threshold
HEADS_FILE = 'lighterglue-xfeat-heads.pt'


def load_gray(path: str) -> torch.Tensor:
    from PIL import Image
    a = np.asarray(Image.open(path).convert('L'), dtype=np.float32) / 255.0
    return torch.from_numpy(a)[None, None]


def image_pairs(data: str, frames: List[int]) -> List[Tuple[str, str]]:
    """Stereo (cam0_k, cam1_k) and temporal (cam0_k, cam0_k+2) pairs of the given frames."""
    names = sorted(f for f in os.listdir(os.path.join(data, 'cam0', 'data')) if f.endswith('.png'))
    c0 = [os.path.join(data, 'cam0', 'data', n) for n in names]
    c1 = [os.path.join(data, 'cam1', 'data', n) for n in names]
    pairs = []
    for k in frames:
        if k < len(names):
            pairs.append((c0[k], c1[k]))
        if k + 2 < len(names):
            pairs.append((c0[k], c0[k + 2]))
    return pairs


def other_scene_pairs(photos: str) -> List[Tuple[str, str]]:
    """Held-out pairs of real scenes the heads never see: TUM RGB-D (k, k+2) and KITTI (k, k+1)."""
    pairs = []
    for sub, step in (('tum', 2), ('kitti', 1)):
        d = os.path.join(photos, sub)
        if not os.path.isdir(d):
            continue
        names = sorted(f for f in os.listdir(d) if f.endswith('.png'))
        pairs += [(os.path.join(d, names[k]), os.path.join(d, names[k + step])) for k in range(0, len(names) - step, 2)]
    return pairs


def spread_over_grid(kpts: torch.Tensor, scores: torch.Tensor, budget: int, cell_px: int) -> torch.Tensor:
    """Indices of the keypoints the C++ LearnedExtractor keeps (frontend/learned_extractor.cpp
    SpreadOverGrid): the smallest per-cell quota q that fills the budget, up to q per cell in
    score order, the last-rank ones trimmed weakest first."""
    order = torch.sort(scores, descending=True, stable=True)[1].tolist()
    if len(order) <= budget:
        return torch.tensor(order, dtype=torch.long)
    cols = int(kpts[:, 0].max().item()) // cell_px + 1
    cell = ((kpts[:, 1] // cell_px) * cols + kpts[:, 0] // cell_px).long().tolist()
    count = {}
    for c in cell:
        count[c] = count.get(c, 0) + 1
    lo, hi = 1, max(count.values())
    while lo < hi:
        mid = (lo + hi) // 2
        if sum(min(v, mid) for v in count.values()) >= budget:
            hi = mid
        else:
            lo = mid + 1
    taken, keep, last = {}, [], []
    for i in order:
        t = taken.get(cell[i], 0)
        if t >= lo:
            continue
        taken[cell[i]] = t + 1
        (last if t + 1 == lo else keep).append(i)
    keep += last[:max(0, budget - len(keep))]
    keep.sort(key=lambda i: -float(scores[i]))
    return torch.tensor(keep, dtype=torch.long)


def match_ids(scores: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
    """Per point of each image the index of its mutual match (score > FILTER) or -1."""
    n, m = scores.shape[1] - 1, scores.shape[2] - 1
    i0, i1, _ = lightglue.filter_matches(scores, FILTER)
    a = torch.full((n,), -1, dtype=torch.long)
    b = torch.full((m,), -1, dtype=torch.long)
    a[i0], b[i1] = i1, i0
    return a, b


def layer_states(model: lightglue.LightGlue, f0, f1, size):
    """Frozen forward: the (d0, d1) after every layer, and the final matches."""
    (k0, d0), (k1, d1) = f0, f1
    e0 = model.posenc(lightglue.normalize_keypoints(k0, size)[None])
    e1 = model.posenc(lightglue.normalize_keypoints(k1, size)[None])
    x0, x1 = model.input_proj(d0[None]), model.input_proj(d1[None])
    states = []
    for layer in model.transformers:
        x0, x1 = layer(x0, x1, e0, e1)
        states.append((x0.detach(), x1.detach()))
    final = model.log_assignment[model.n_layers - 1](*states[-1])
    return states, match_ids(final)


def assignment_loss(scores: torch.Tensor, target: Tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
    a, b = target
    s = scores[0]
    n, m = s.shape[0] - 1, s.shape[1] - 1
    matched = torch.nonzero(a >= 0)[:, 0]
    pos = s[matched, a[matched]]
    neg0 = s[torch.nonzero(a < 0)[:, 0], m]
    neg1 = s[n, torch.nonzero(b < 0)[:, 0]]
    terms = [-pos.mean()] if pos.numel() else []
    negs = torch.cat([neg0, neg1])
    if negs.numel():
        terms.append(-negs.mean())
    return sum(terms) / len(terms)


def confidence_targets(head, state, final) -> Tuple[torch.Tensor, torch.Tensor]:
    with torch.no_grad():
        a, b = match_ids(head(*state))
    return (a == final[0]).float(), (b == final[1]).float()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', required=True, help='folder; the heads go to OUT/%s' % HEADS_FILE)
    p.add_argument('--onnx', default=model_io.shared_path('models', 'xfeat', 'lighterglue_L3.onnx'))
    p.add_argument('--xfeat', default=model_io.shared_path('models', 'xfeat', 'xfeat_1024_640x360.onnx'))
    p.add_argument('--data', default=model_io.shared_path('data', 'euroc_v101_micro', 'mav0'))
    p.add_argument('--photos', default=model_io.shared_path('data', 'photos', 'assets'),
                   help='held-out pairs of other scenes (tum/, kitti/); a missing folder is skipped')
    p.add_argument('--steps', type=int, default=150)
    p.add_argument('--batch', type=int, default=8, help='image pairs per step of the assignment heads')
    p.add_argument('--top-k', type=int, default=512)
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--frames', type=int, default=0, help='use only the first N frames (0: all; for tests)')
    a = p.parse_args(argv)
    for path in (a.onnx, a.xfeat, os.path.join(a.data, 'cam0', 'data')):
        if not os.path.exists(path):
            print('train_lighterglue_heads: not found: %s (../shared is needed)' % path, file=sys.stderr)
            return 2
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    model = lightglue.lighterglue_from_onnx(a.onnx)
    extractor = xfeat.xfeat_from_onnx(a.xfeat)
    n_frames = len([f for f in os.listdir(os.path.join(a.data, 'cam0', 'data')) if f.endswith('.png')])
    if a.frames > 0:
        n_frames = min(n_frames, a.frames)
    cache = {}

    def features(path, spread):
        # Both keypoint sets the matcher meets: XFeat's own top-k, and the tracker's (4x the
        # budget of candidates spread over 64 px cells, as the EuRoC configs set it).
        if (path, spread) not in cache:
            with torch.no_grad():
                img = load_gray(path)
                if spread:
                    k, sc, d, _ = extractor(img, 4 * a.top_k, 0.0)
                    keep = spread_over_grid(k, sc, a.top_k, 64)
                    k, d = k[keep], d[keep]
                else:
                    k, _, d, _ = extractor(img, a.top_k, 0.05)
            cache[(path, spread)] = (k, d, torch.tensor([float(img.shape[3]), float(img.shape[2])]))
        return cache[(path, spread)]

    def dataset(pairs):
        out = []
        with torch.no_grad():
            for p0, p1 in pairs:
                for spread in (False, True):
                    k0, d0, size = features(p0, spread)
                    k1, d1, _ = features(p1, spread)
                    out.append(layer_states(model, (k0, d0), (k1, d1), size))
        return out

    train = dataset(image_pairs(a.data, list(range(1, n_frames, 2))))
    held_sets = [("the slice's even frames", dataset(image_pairs(a.data, list(range(0, n_frames, 2)))))]
    if a.frames == 0:  # the test's short runs skip the other scenes
        held_sets.append(('other scenes (TUM RGB-D, KITTI)', dataset(other_scene_pairs(a.photos))))
    last = model.n_layers - 1
    heads = torch.nn.ModuleList([lightglue.MatchAssignment(model.descriptor_dim) for _ in range(last)])
    for h in heads:
        h.load_state_dict(model.log_assignment[last].state_dict())
    opt = torch.optim.Adam(heads.parameters(), lr=1e-3)
    g = torch.Generator().manual_seed(a.seed)
    for _ in range(a.steps):  # mini-batches of pairs: a full pass costs ~1 s per step here
        batch = torch.randperm(len(train), generator=g)[:a.batch].tolist()
        opt.zero_grad()
        loss = sum(assignment_loss(heads[l](*train[i][0][l]), train[i][1]) for i in batch for l in range(last))
        (loss / len(batch)).backward()
        opt.step()
    confs = torch.nn.ModuleList([lightglue.TokenConfidence(model.descriptor_dim) for _ in range(last)])
    targets = [[confidence_targets(heads[l], st[l], fin) for l in range(last)] for st, fin in train]
    opt = torch.optim.Adam(confs.parameters(), lr=1e-2)
    for _ in range(a.steps):
        opt.zero_grad()
        loss = 0.0
        for (st, _), tg in zip(train, targets):
            for l in range(last):
                c0, c1 = confs[l](*st[l])
                loss = loss + F.binary_cross_entropy(c0[0], tg[l][0]) + F.binary_cross_entropy(c1[0], tg[l][1])
        (loss / len(train)).backward()
        opt.step()
    sd = {}
    for l in range(last):
        sd.update({'log_assignment.%d.%s' % (l, k): v.detach().clone() for k, v in heads[l].state_dict().items()})
        sd.update({'token_confidence.%d.%s' % (l, k): v.detach().clone() for k, v in confs[l].state_dict().items()})
    os.makedirs(a.out, exist_ok=True)
    out = os.path.join(a.out, HEADS_FILE)
    torch.save(sd, out)
    print('wrote %s (%d pairs for training, %s held out)' % (
        out, len(train), ', '.join('%d of %s' % (len(h), name) for name, h in held_sets)))
    with torch.no_grad():
        for name, held in held_sets:
            if not held:
                continue
            for l in range(last):
                agree, n, n_conf, conf_right = 0.0, 0, 0.0, 0.0
                for st, fin in held:
                    m0, m1 = match_ids(heads[l](*st[l]))
                    c0, c1 = confs[l](*st[l])
                    same = torch.cat([m0 == fin[0], m1 == fin[1]])
                    confident = torch.cat([c0[0], c1[0]]) > float(model.confidence_thresholds[l])
                    agree += float(same.float().sum())
                    n += same.numel()
                    n_conf += float(confident.float().sum())
                    conf_right += float((same & confident).float().sum())
                print('held out, %s, layer %d: prediction = final for %.1f %% of points; %.1f %% confident, of '
                      'which %.1f %% right' % (name, l + 1, 100 * agree / n, 100 * n_conf / n,
                                               100 * conf_right / max(n_conf, 1.0)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
