#!/usr/bin/python3
"""Soak run: `dkvins run` (threaded) on a long simulated sequence, sampling its memory.

Renders a feature-level simulated sequence (`dkvins sim --features-only`), runs the pipeline on
it while reading VmRSS from /proc/<pid>/status every second, then writes
  OUT/rss.csv         t_s,rss_mib
  OUT/ate.csv         minute,t0_s,t1_s,poses,rmse_m   (one global SE3 alignment, error per minute)
  OUT/soak.png        memory and error over time
  OUT/summary.json    slope of RSS after the warm-up (MiB/min), peak RSS, ATE per minute, verdict
Exit 1 when the slope or the error exceed the limits (--max-slope, --max-ate).
"""
import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def read_rss_mib(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def seconds_to_ns(text):
    whole, _, frac = text.partition(".")
    return int(whole) * 1_000_000_000 + int((frac + "000000000")[:9])


def read_tum(path):
    stamps, pos = [], []
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            v = line.split()
            stamps.append(seconds_to_ns(v[0]))
            pos.append([float(x) for x in v[1:4]])
    return np.array(stamps, dtype=np.int64), np.array(pos)


def read_gt(path):
    gt = {}
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            v = line.split(",")
            gt[int(v[0])] = [float(x) for x in v[1:4]]
    return gt


def align_se3(est, gt):
    """Rotation + translation minimizing |R est + t - gt| (Umeyama 1991, without scale)."""
    me, mg = est.mean(0), gt.mean(0)
    u, _, vt = np.linalg.svd((gt - mg).T @ (est - me))
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1
    r = u @ s @ vt
    return r, mg - r @ me


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dkvins", required=True, help="path to the dkvins binary")
    ap.add_argument("--config", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--duration", type=float, default=600)
    ap.add_argument("--landmarks", type=int, default=600)
    ap.add_argument("--trajectory", default="loop")
    ap.add_argument("--warmup", type=float, default=60, help="seconds of wall time excluded from the slope fit")
    ap.add_argument("--max-slope", type=float, default=1.0, help="MiB per minute")
    ap.add_argument("--max-ate", type=float, default=0.5, help="m, worst per-minute rmse")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    seq = os.path.join(a.out, "sequence")
    if not os.path.exists(os.path.join(seq, "mav0/features0/data.csv")):
        subprocess.run([a.dkvins, "sim", "--out", seq, "--features-only", "--duration", str(a.duration),
                        "--landmarks", str(a.landmarks), "--trajectory", a.trajectory, "--quiet"], check=True)
    run_out = os.path.join(a.out, "run")
    log = open(os.path.join(a.out, "run.log"), "w")
    t_start = time.time()
    p = subprocess.Popen([a.dkvins, "run", "--dataset", seq, "--config", a.config, "--out", run_out, "--no-progress", "--overwrite"],
                         stdout=log, stderr=subprocess.STDOUT)
    samples = []
    with open(os.path.join(a.out, "rss.csv"), "w") as f:  # written as it goes: a killed soak keeps its curve
        f.write("t_s,rss_mib\n")
        while p.poll() is None:
            rss = read_rss_mib(p.pid)
            if rss is not None:
                samples.append((time.time() - t_start, rss))
                f.write(f"{samples[-1][0]:.1f},{rss:.2f}\n")
                f.flush()
            time.sleep(1.0)
    wall = time.time() - t_start
    log.close()
    if p.returncode != 0:
        print(f"soak: dkvins run exited {p.returncode}, see {a.out}/run.log")
        return 1

    s = np.array(samples)
    fit = s[s[:, 0] >= min(a.warmup, 0.5 * wall)]
    slope = float(np.polyfit(fit[:, 0] / 60.0, fit[:, 1], 1)[0]) if len(fit) >= 3 else float("nan")

    stamps, est = read_tum(os.path.join(run_out, "trajectory.tum"))
    gt_map = read_gt(os.path.join(seq, "mav0/state_groundtruth_estimate0/data.csv"))
    keep = np.array([t in gt_map for t in stamps])
    stamps, est = stamps[keep], est[keep]
    gt = np.array([gt_map[t] for t in stamps])
    r, tr = align_se3(est, gt)
    err = np.linalg.norm((est @ r.T + tr) - gt, axis=1)
    t_rel = (stamps - stamps[0]) / 1e9
    minutes = []
    for m in range(int(np.ceil(t_rel[-1] / 60.0 + 1e-9))):
        sel = (t_rel >= 60 * m) & (t_rel < 60 * (m + 1))
        if sel.any():
            minutes.append({"minute": m, "poses": int(sel.sum()), "rmse_m": float(np.sqrt(np.mean(err[sel] ** 2)))})
    with open(os.path.join(a.out, "ate.csv"), "w") as f:
        f.write("minute,t0_s,t1_s,poses,rmse_m\n")
        for m in minutes:
            f.write(f"{m['minute']},{60 * m['minute']},{60 * (m['minute'] + 1)},{m['poses']},{m['rmse_m']:.4f}\n")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, figsize=(8, 6))
        ax[0].plot(s[:, 0], s[:, 1])
        ax[0].set_xlabel("wall time [s]")
        ax[0].set_ylabel("VmRSS [MiB]")
        ax[0].set_title(f"dkvins run, {a.duration:.0f} s simulated ({a.trajectory}): slope {slope:.3f} MiB/min after {a.warmup:.0f} s")
        ax[1].plot(t_rel, err)
        ax[1].set_xlabel("sequence time [s]")
        ax[1].set_ylabel("position error [m] (SE3-aligned)")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "soak.png"), dpi=90)
    except ImportError:
        print("soak: matplotlib missing, no plot")

    worst = max(m["rmse_m"] for m in minutes)
    ok = slope <= a.max_slope and worst <= a.max_ate
    summary = {"duration_s": a.duration, "landmarks": a.landmarks, "trajectory": a.trajectory, "wall_s": wall,
               "samples": len(samples), "rss_start_mib": float(s[0, 1]), "rss_peak_mib": float(s[:, 1].max()),
               "rss_end_mib": float(s[-1, 1]), "slope_mib_per_min": slope, "fit_from_s": float(fit[0, 0]) if len(fit) else None,
               "poses": int(len(stamps)), "ate_rmse_m": float(np.sqrt(np.mean(err ** 2))), "ate_per_minute": minutes,
               "worst_minute_rmse_m": worst, "ok": ok}
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    print(f"soak: {len(samples)} RSS samples over {wall:.0f} s: start {s[0, 1]:.1f} MiB, peak {s[:, 1].max():.1f} MiB, "
          f"end {s[-1, 1]:.1f} MiB, slope {slope:.3f} MiB/min (after {a.warmup:.0f} s)")
    print(f"soak: ATE {summary['ate_rmse_m']:.4f} m over {len(stamps)} poses; per minute: "
          + ", ".join(f"{m['rmse_m']:.3f}" for m in minutes) + f" m -> {'OK' if ok else 'FAIL'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
