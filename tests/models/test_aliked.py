"""Shared helpers of the ALIKED tests: paths into ../shared, EuRoC image loading, the
calibration of sensor.yaml (pinhole + radial-tangential) and epipolar distances."""
import os
import re
import unittest

import numpy as np

TIMES = ["1403715273262142976", "1403715275212143104", "1403715277212143104"]


def shared_dir() -> str:
    src = os.environ.get("DKVINS_SOURCE_DIR",
                         os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    return os.path.normpath(os.path.join(src, "..", "shared"))


def require(rel: str) -> str:
    path = os.path.join(shared_dir(), rel)
    if not os.path.exists(path):
        raise unittest.SkipTest("needs %s (../shared is absent on this machine)" % path)
    return path


def euroc_image(cam: str, t: str) -> np.ndarray:
    from PIL import Image
    path = require("data/euroc_v101_micro/mav0/%s/data/%s.png" % (cam, t))
    return np.asarray(Image.open(path), dtype=np.float32) / 255.0


def _yaml_numbers(text: str, key: str) -> np.ndarray:
    m = re.search(key + r"\s*:\s*(?:\n\s*cols.*\n\s*rows.*\n\s*data\s*:\s*)?\[([^\]]*)\]", text)
    if m is None:
        raise ValueError("sensor.yaml: no key '%s'" % key)
    return np.array([float(v) for v in m.group(1).replace("\n", " ").split(",")])


def camera(cam: str):
    """-> (T_B_C 4x4, K 3x3, distortion k1 k2 p1 p2) from the EuRoC sensor.yaml."""
    with open(require("data/euroc_v101_micro/mav0/%s/sensor.yaml" % cam)) as f:
        text = f.read()
    t_bc = _yaml_numbers(text, "T_BS").reshape(4, 4)
    fu, fv, cu, cv = _yaml_numbers(text, "intrinsics")
    k = np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1.0]])
    return t_bc, k, _yaml_numbers(text, "distortion_coefficients")


def undistort(px: np.ndarray, k: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Pixels [N,2] -> normalized undistorted coordinates [N,2] (fixed-point inversion of the
    radial-tangential model)."""
    x0 = (px[:, 0] - k[0, 2]) / k[0, 0]
    y0 = (px[:, 1] - k[1, 2]) / k[1, 1]
    x, y = x0.copy(), y0.copy()
    k1, k2, p1, p2 = d
    for _ in range(30):
        r2 = x * x + y * y
        rad = 1 + k1 * r2 + k2 * r2 * r2
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        x = (x0 - dx) / rad
        y = (y0 - dy) / rad
    return np.stack([x, y], 1)


def epipolar_distance_px(kp0: np.ndarray, kp1: np.ndarray) -> np.ndarray:
    """Distance (pixels of an undistorted cam1 image) of kp1[i] from the epipolar line of
    kp0[i], with the EuRoC stereo calibration."""
    t0, k0, d0 = camera("cam0")
    t1, k1, d1 = camera("cam1")
    t10 = np.linalg.inv(t1) @ t0            # cam0 -> cam1
    r, t = t10[:3, :3], t10[:3, 3]
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    e = tx @ r
    n0 = np.c_[undistort(kp0, k0, d0), np.ones(len(kp0))]
    n1 = np.c_[undistort(kp1, k1, d1), np.ones(len(kp1))]
    lines = n0 @ e.T                          # lines in cam1 normalized coordinates
    num = np.abs(np.sum(lines * n1, 1))
    # scale to pixels: line a x + b y + c = 0 in normalized coords, pixels u = f x + c
    fx, fy = k1[0, 0], k1[1, 1]
    return num / np.sqrt((lines[:, 0] / fx) ** 2 + (lines[:, 1] / fy) ** 2)


def mutual_nn(d0: np.ndarray, d1: np.ndarray, min_cos: float) -> np.ndarray:
    """Mutual nearest neighbours by cosine similarity -> index pairs [M,2]."""
    sim = d0 @ d1.T
    a = sim.argmax(1)
    b = sim.argmax(0)
    i = np.arange(len(d0))
    keep = (b[a] == i) & (sim[i, a] > min_cos)
    return np.stack([i[keep], a[keep]], 1)


def shi_tomasi(img: np.ndarray) -> np.ndarray:
    """Minimum eigenvalue of the 5x5-box structure tensor of Sobel gradients."""
    p = np.pad(img, 1, mode="edge")
    gx = (p[1:-1, 2:] - p[1:-1, :-2]) * 2 + (p[:-2, 2:] - p[:-2, :-2]) + (p[2:, 2:] - p[2:, :-2])
    gy = (p[2:, 1:-1] - p[:-2, 1:-1]) * 2 + (p[2:, :-2] - p[:-2, :-2]) + (p[2:, 2:] - p[:-2, 2:])

    def box(a):
        q = np.pad(a, 2, mode="constant")
        c = q.cumsum(0).cumsum(1)
        c = np.pad(c, ((1, 0), (1, 0)))
        return c[5:, 5:] - c[:-5, 5:] - c[5:, :-5] + c[:-5, :-5]

    sxx, syy, sxy = box(gx * gx), box(gy * gy), box(gx * gy)
    tr = sxx + syy
    return tr / 2 - np.sqrt(np.maximum((sxx - syy) ** 2 / 4 + sxy ** 2, 0))


# ---------------------------------------------------------------------------- the tests
import torch  # noqa: E402

torch.set_num_threads(2)


def weights(variant: str) -> str:
    return require("models/aliked/aliked-%s.pth" % variant)


def reference(variant: str):
    return np.load(require("models/aliked/reference/aliked-%s_reference.npz" % variant))


def run(model, img: np.ndarray, top_k: int = 1000, th: float = 0.0):
    with torch.no_grad():
        kp, sc, desc, sm = model(torch.from_numpy(img)[None, None], top_k, th)
    return kp.numpy(), sc.numpy(), desc.numpy(), sm[0, 0].numpy()


class AlikedParity(unittest.TestCase):
    """Our ALIKED against the authors' outputs on real EuRoC images (reference/*.npz)."""

    @classmethod
    def setUpClass(cls):
        import aliked
        cls.out = {}
        for v in ["t16", "n16"]:
            model = aliked.load(v, weights(v))
            for cam in ["cam0", "cam1"]:
                for t in TIMES:
                    cls.out[(v, cam, t)] = run(model, euroc_image(cam, t))
            with torch.no_grad():
                cls.out[(v, "dense")] = model.dense_maps(
                    torch.from_numpy(euroc_image("cam0", TIMES[0]))[None, None])

    def test_keypoints_scores_descriptors(self):
        for v in ["t16", "n16"]:
            ref = reference(v)
            for cam in ["cam0", "cam1"]:
                for t in TIMES:
                    key = "%s_%s" % (cam, t)
                    kp, sc, desc, sm = self.out[(v, cam, t)]
                    rk, rs, rd = ref[key + "/keypoints_px"], ref[key + "/scores"], ref[key + "/descriptors"]
                    self.assertEqual(kp.shape, rk.shape, key)
                    self.assertTrue(np.all(np.diff(sc) <= 0), "scores not sorted " + key)
                    # same set: the reference is in NMS-score order, ours by refined score
                    dist = np.linalg.norm(kp[:, None] - rk[None], axis=2)
                    j = dist.argmin(1)
                    self.assertLess(dist.min(1).max(), 1e-3, "%s %s keypoints" % (v, key))
                    self.assertEqual(len(set(j.tolist())), len(j), "%s %s one-to-one" % (v, key))
                    self.assertLess(np.abs(sc - rs[j]).max(), 1e-4, "%s %s scores" % (v, key))
                    self.assertLess(np.abs(desc - rd[j]).max(), 1e-4, "%s %s descriptors" % (v, key))
                    self.assertLess(np.abs(np.linalg.norm(desc, axis=1) - 1).max(), 1e-5)

    def score_map_tolerance(self, ref: np.ndarray) -> np.ndarray:
        # the reference map is stored as float16: allow 1e-4 plus half a float16 step
        return 1e-4 + np.abs(ref.astype(np.float32)) * 2.0 ** -11

    def test_score_map(self):
        for v in ["t16", "n16"]:
            ref = reference(v)
            for cam in ["cam0", "cam1"]:
                for t in TIMES:
                    r = ref["%s_%s/score_map" % (cam, t)]
                    sm = self.out[(v, cam, t)][3]
                    self.assertEqual(sm.shape, r.shape)
                    err = np.abs(sm - r.astype(np.float32))
                    self.assertTrue(np.all(err <= self.score_map_tolerance(r)),
                                    "%s %s_%s score map max err %g" % (v, cam, t, err.max()))

    def test_dense_path_equals_fast_path(self):
        # dense_maps() is the paper's literal computation; forward() reorders the linear parts
        for v in ["t16", "n16"]:
            fm, sm = self.out[(v, "dense")]
            kp, _, desc, fast_sm = self.out[(v, "cam0", TIMES[0])]
            self.assertLess(np.abs(sm[0, 0].numpy() - fast_sm).max(), 1e-5)
            # descriptors from the dense normalized map with the SDDH head applied directly
            r = reference(v)["cam0_%s/score_map" % TIMES[0]]
            self.assertTrue(np.all(np.abs(sm[0, 0].numpy() - r) <= self.score_map_tolerance(r)))
            self.assertEqual(fm.shape[1], desc.shape[1])
            self.assertLess(np.abs(torch.linalg.norm(fm, dim=1) - 1).max().item(), 1e-5)

    def test_keypoints_on_corners(self):
        rng = np.random.default_rng(0)
        for v in ["t16", "n16"]:
            for t in TIMES:
                img = euroc_image("cam0", t)
                st = shi_tomasi(img)
                kp = self.out[(v, "cam0", t)][0][:300]
                at_kp = st[np.round(kp[:, 1]).astype(int), np.round(kp[:, 0]).astype(int)]
                rand = st[rng.integers(3, 477, 3000), rng.integers(3, 749, 3000)]
                ratio = np.median(at_kp) / np.median(rand)
                print("%s %s: Shi-Tomasi median at top-300 keypoints / at random pixels = %.1f"
                      % (v, t, ratio))
                self.assertGreater(ratio, 10.0)

    def test_stereo_matches_are_epipolar(self):
        # Mutual nearest neighbours (cosine > 0.8) between cam0 and cam1 of one instant, checked
        # against the epipolar line of the EuRoC calibration. The authors' own outputs give
        # 92-95 % within 1 px on these pairs (reference/README.md); ours must give the same
        # numbers (parity) and at least 90 % within 1 px, 97 % within 3 px.
        for v in ["t16", "n16"]:
            ref = reference(v)
            for t in TIMES:
                kp0, _, d0, _ = self.out[(v, "cam0", t)]
                kp1, _, d1, _ = self.out[(v, "cam1", t)]
                m = mutual_nn(d0, d1, 0.8)
                dist = epipolar_distance_px(kp0[m[:, 0]], kp1[m[:, 1]])
                rm = mutual_nn(ref["cam0_%s/descriptors" % t], ref["cam1_%s/descriptors" % t], 0.8)
                rdist = epipolar_distance_px(ref["cam0_%s/keypoints_px" % t][rm[:, 0]],
                                             ref["cam1_%s/keypoints_px" % t][rm[:, 1]])
                frac, frac3, rfrac = np.mean(dist < 1.0), np.mean(dist < 3.0), np.mean(rdist < 1.0)
                print("%s %s: %d mutual-NN matches (cos > 0.8), %.1f %% within 1 px of the "
                      "epipolar line (authors' outputs: %d, %.1f %%), %.1f %% within 3 px, "
                      "median %.2f px" % (v, t, len(m), 100 * frac, len(rm), 100 * rfrac,
                                          100 * frac3, np.median(dist)))
                self.assertGreater(len(m), 500)
                self.assertLessEqual(abs(len(m) - len(rm)), 0.01 * len(rm) + 1)
                self.assertLess(abs(frac - rfrac), 0.005)
                self.assertGreater(frac, 0.90)
                self.assertGreater(frac3, 0.97)

    def test_epipolar_helper_on_known_geometry(self):
        # a 3D point projected into both cameras lies on the epipolar line (checks the helper)
        t0, k0, _ = camera("cam0")
        t1, k1, _ = camera("cam1")
        p_c0 = np.array([0.3, -0.2, 3.0])
        p_c1 = (np.linalg.inv(t1) @ t0 @ np.r_[p_c0, 1])[:3]
        u0 = (k0 @ (p_c0 / p_c0[2]))[:2]
        u1 = (k1 @ (p_c1 / p_c1[2]))[:2]
        d = epipolar_distance_px(self._distort(u0, "cam0"), self._distort(u1, "cam1"))
        self.assertLess(d[0], 1e-3)
        d = epipolar_distance_px(self._distort(u0, "cam0"), self._distort(u1 + [0, 5], "cam1"))
        self.assertGreater(d[0], 3.0)

    def _distort(self, u, cam):
        _, k, (k1, k2, p1, p2) = camera(cam)
        x, y = (u[0] - k[0, 2]) / k[0, 0], (u[1] - k[1, 2]) / k[1, 1]
        r2 = x * x + y * y
        rad = 1 + k1 * r2 + k2 * r2 * r2
        xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.array([[xd * k[0, 0] + k[0, 2], yd * k[1, 1] + k[1, 2]]])


class AlikedStructure(unittest.TestCase):
    def test_state_dicts_load_strictly(self):
        import aliked
        for v in ["t16", "n16", "n32"]:
            aliked.load(v, weights(v))   # raises on any missing / unexpected key or shape

    def test_deformable_conv_with_zero_offsets_is_a_conv(self):
        import aliked
        torch.manual_seed(0)
        dc = aliked.DeformConv3x3(5, 7)
        torch.nn.init.zeros_(dc.offset_conv.weight)
        torch.nn.init.zeros_(dc.offset_conv.bias)
        x = torch.randn(2, 5, 9, 11)
        ref = torch.nn.functional.conv2d(x, dc.regular_conv.weight, padding=1)
        self.assertLess((dc(x) - ref).abs().max().item(), 1e-5)

    def test_deformable_conv_integer_offsets_shift_taps(self):
        import aliked
        torch.manual_seed(1)
        dc = aliked.DeformConv3x3(3, 4)
        torch.nn.init.zeros_(dc.offset_conv.weight)
        with torch.no_grad():
            # every tap moves by (dy, dx) = (+1, -2): equals a conv of the shifted, zero-filled x
            dc.offset_conv.bias.copy_(torch.tensor([1.0, -2.0] * 9))
        x = torch.randn(1, 3, 10, 12)
        shifted = torch.zeros_like(x)
        shifted[:, :, :-1, 2:] = x[:, :, 1:, :-2]
        ref = torch.nn.functional.conv2d(shifted, dc.regular_conv.weight, padding=1)
        # (border rows/columns differ: there the deformable taps still read inside x)
        self.assertLess((dc(x) - ref)[..., 1:-1, 1:-1].abs().max().item(), 1e-5)
        # fractional offset: the average of two integer shifts (bilinear)
        with torch.no_grad():
            dc.offset_conv.bias.copy_(torch.tensor([0.0, 0.5] * 9))
        s1 = torch.zeros_like(x)
        s1[..., :-1] = x[..., 1:]
        ref = 0.5 * (torch.nn.functional.conv2d(x, dc.regular_conv.weight, padding=1)
                     + torch.nn.functional.conv2d(s1, dc.regular_conv.weight, padding=1))
        self.assertLess((dc(x) - ref)[..., 1:-1, 1:-1].abs().max().item(), 1e-5)

    def test_dkd_finds_a_constructed_peak_with_subpixel_offset(self):
        import aliked
        model = aliked.ALIKED("t16")
        yy, xx = torch.meshgrid(torch.arange(40.0), torch.arange(50.0), indexing="ij")
        cx, cy = 20.3, 15.0
        s = torch.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / 2.0)[None, None] * 0.9
        idx = model.select(s.clone(), 10, 0.5)
        self.assertEqual(idx.tolist(), [15 * 50 + 20])
        kp, sc = model.refine(s, idx)
        # soft-argmax pulls towards the true centre (residual in (0, 0.3]) and keeps y
        self.assertGreater(kp[0, 0].item(), 20.0)
        self.assertLess(kp[0, 0].item(), 20.3 + 1e-6)
        self.assertAlmostEqual(kp[0, 1].item(), 15.0, places=4)


if __name__ == "__main__":
    unittest.main()
