#!/usr/bin/python3
"""Independent numpy re-implementation of evo's APE/RPE pipeline (translation and rotation parts).

Used to produce the expected values of tests/eval/evo_parity_test.cpp, since evo itself is
not installed. Written from evo's documented behaviour (own code, not evo's):
  * loading: TUM `t x y z qx qy qz qw` (t float seconds, '#' lines skipped); EuRoC csv
    `t_ns, x, y, z, qw, qx, qy, qz, ...` with t = ns / 1e9 as float64 (as evo's readers do);
  * association (evo sync.associate_trajectories, nearest_time): iterate the trajectory with
    fewer poses (the estimate on a tie), take for each pose the argmin of |dt| in the other
    (first index on ties), keep the pair when |dt| <= max_diff; duplicates are kept;
  * alignment (evo `-a`, `-a --correct_scale`): Umeyama on positions, estimate -> reference;
    the estimate is scaled (positions only) then left-multiplied by (R, t);
  * APE translation part: |p_est - p_ref| per pose; statistics as numpy (np.std, ddof 0);
  * RPE translation part, consecutive pairs (all_pairs off), pairs chosen on the aligned
    estimate: frames: ids 0, d, 2d...; metres: ids where the path accumulated since the last
    id reaches delta; E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), error |trans(E)|;
  * rotation parts (evo `-r angle_deg`): the rotation angle of E in degrees, E = Q_i^-1 P_i for
    APE and the RPE E above; angle = atan2(|vee(R - R^T)| / 2, (trace R - 1) / 2), accurate
    near 0 and pi.

Usage: evo_reference.py EST GT [--align se3|sim3|none] [--max-diff 0.01]
                         [--delta 1] [--delta-unit f|m]
Prints JSON with full-precision numbers.
"""
import argparse
import json

import numpy as np


def quat_to_matrix(w, x, y, z):
    q = np.array([w, x, y, z], dtype=np.float64)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def load(path):
    """Returns (stamps [s], poses Nx4x4)."""
    rows = []
    is_csv = None
    with open(path) as f:
        for line in f:
            s = line.strip()
            if not s or s.startswith('#'):
                continue
            if is_csv is None:
                is_csv = ',' in s
            rows.append([v for v in (s.split(',') if is_csv else s.split())])
    stamps, poses = [], []
    for r in rows:
        if is_csv:
            t = float(int(r[0])) / 1e9
            p = [float(v) for v in r[1:4]]
            qw, qx, qy, qz = [float(v) for v in r[4:8]]
        else:
            t = float(r[0])
            p = [float(v) for v in r[1:4]]
            qx, qy, qz, qw = [float(v) for v in r[4:8]]
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(qw, qx, qy, qz)
        T[:3, 3] = p
        stamps.append(t)
        poses.append(T)
    return np.array(stamps), np.array(poses)


def associate(t_est, t_ref, max_diff):
    """Index lists (est_ids, ref_ids)."""
    ref_longer = len(t_ref) > len(t_est)
    short, long_ = (t_est, t_ref) if ref_longer else (t_ref, t_est)
    ids_s, ids_l = [], []
    for i, t in enumerate(short):
        d = np.abs(long_ - t)
        j = int(np.argmin(d))
        if d[j] <= max_diff:
            ids_s.append(i)
            ids_l.append(j)
    return (ids_s, ids_l) if ref_longer else (ids_l, ids_s)


def umeyama(x, y, with_scale):
    """x, y: 3xN; returns (R, t, c) with y ~= c R x + t."""
    n = x.shape[1]
    mx, my = x.mean(axis=1), y.mean(axis=1)
    var_x = np.sum(np.linalg.norm(x - mx[:, None], axis=0) ** 2) / n
    cov = (y - my[:, None]) @ (x - mx[:, None]).T / n
    u, d, vt = np.linalg.svd(cov)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1
    r = u @ s @ vt
    c = np.trace(np.diag(d) @ s) / var_x if with_scale else 1.0
    t = my - c * r @ mx
    return r, t, c


def inv(T):
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def angle_deg(T):
    r = T[:3, :3]
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return float(np.degrees(np.arctan2(np.linalg.norm(w) / 2, (np.trace(r) - 1) / 2)))


def stats(e):
    e = np.asarray(e, dtype=np.float64)
    return {
        'rmse': float(np.sqrt(np.mean(e ** 2))), 'mean': float(np.mean(e)),
        'median': float(np.median(e)), 'std': float(np.std(e)), 'min': float(np.min(e)),
        'max': float(np.max(e)), 'sse': float(np.sum(e ** 2)), 'count': int(e.size),
    }


def rpe_pairs(poses, delta, unit):
    if unit == 'f':
        ids = list(range(0, len(poses), int(delta)))
    else:
        ids, path = [], 0.0
        prev = poses[0]
        for i, P in enumerate(poses):
            path += float(np.linalg.norm(P[:3, 3] - prev[:3, 3]))
            prev = P
            if path >= delta:
                ids.append(i)
                path = 0.0
    return list(zip(ids, ids[1:]))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('est')
    ap.add_argument('gt')
    ap.add_argument('--align', default='se3', choices=['se3', 'sim3', 'none'])
    ap.add_argument('--max-diff', type=float, default=0.01)
    ap.add_argument('--delta', type=float, default=1.0)
    ap.add_argument('--delta-unit', default='f', choices=['f', 'm'])
    a = ap.parse_args()

    t_est, P = load(a.est)
    t_ref, Q = load(a.gt)
    ie, ir = associate(t_est, t_ref, a.max_diff)
    P, Q = P[ie].copy(), Q[ir].copy()
    scale = 1.0
    if a.align != 'none':
        r, t, scale = umeyama(P[:, :3, 3].T, Q[:, :3, 3].T, a.align == 'sim3')
        A = np.eye(4)
        A[:3, :3], A[:3, 3] = r, t
        P[:, :3, 3] *= scale
        P = np.array([A @ p for p in P])
    ape = np.linalg.norm(P[:, :3, 3] - Q[:, :3, 3], axis=1)
    pairs = rpe_pairs(P, a.delta, a.delta_unit)
    rpe = [np.linalg.norm((inv(inv(Q[i]) @ Q[j]) @ (inv(P[i]) @ P[j]))[:3, 3]) for i, j in pairs]
    ape_rot = [angle_deg(inv(Q[k]) @ P[k]) for k in range(len(P))]
    rpe_rot = [angle_deg(inv(inv(Q[i]) @ Q[j]) @ (inv(P[i]) @ P[j])) for i, j in pairs]
    out = {'matched': len(ie), 'scale': float(scale), 'ape': stats(ape),
           'rpe': stats(rpe) if rpe else {'count': 0},
           'ape_rot_deg': stats(ape_rot), 'rpe_rot_deg': stats(rpe_rot) if rpe_rot else {'count': 0}}
    print(json.dumps(out, indent=1))


if __name__ == '__main__':
    main()
