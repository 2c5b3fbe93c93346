"""DISK (tools/models/disk.py): the official checkpoint layout (random weights), shapes,
detection logic on constructed heatmaps, TorchScript / ONNX export."""
import os
import subprocess
import sys
import tempfile
import unittest

import torch

import disk

torch.set_num_threads(2)
TOOLS = os.path.join(os.environ.get("DKVINS_SOURCE_DIR",
                                    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")),
                     "tools", "models")


def official_keys():
    """Parameter names of cvlab-epfl/disk depth-save.pth['extractor'] (thin U-Net of the
    `unets` package: down blocks (downsample, (norm, PReLU, dropout, conv)); up blocks
    .conv = (norm, PReLU, dropout, conv); InstanceNorm without affine has no parameters)."""
    keys = {"unet.path_down.0.1.3.weight": (16, 3, 5, 5), "unet.path_down.0.1.3.bias": (16,)}
    down = [3, 16, 32, 64, 64, 64]
    for i in range(1, 5):
        keys["unet.path_down.%d.1.1.weight" % i] = (down[i],)
        keys["unet.path_down.%d.1.3.weight" % i] = (down[i + 1], down[i], 5, 5)
        keys["unet.path_down.%d.1.3.bias" % i] = (down[i + 1],)
    for j, (cin, cout) in enumerate([(128, 64), (128, 64), (96, 64), (80, 129)]):
        keys["unet.path_up.%d.conv.1.weight" % j] = (cin,)
        keys["unet.path_up.%d.conv.3.weight" % j] = (cout, cin, 5, 5)
        keys["unet.path_up.%d.conv.3.bias" % j] = (cout,)
    return keys


class DiskLayout(unittest.TestCase):
    def test_state_dict_matches_official_layout_and_reloads_strictly(self):
        torch.manual_seed(0)
        model = disk.DISK().eval()
        sd = model.state_dict()
        self.assertEqual({k: tuple(v.shape) for k, v in sd.items()}, official_keys())
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "depth-save.pth")
            torch.save({"extractor": sd, "epoch": 0}, path)   # the official file's structure
            again = disk.load(path)
            bad = os.path.join(tmp, "bad.pth")
            torch.save(sd, bad)
            with self.assertRaises(ValueError):
                disk.load(bad)
        img = torch.rand(1, 1, 96, 130)
        with torch.no_grad():
            a, b = model(img, 50, 0.0), again(img, 50, 0.0)
        for x, y in zip(a, b):
            self.assertTrue(torch.equal(x, y))

    def test_shapes_and_normalization(self):
        torch.manual_seed(1)
        model = disk.DISK().eval()
        with torch.no_grad():
            kp, sc, desc, heat = model(torch.rand(1, 1, 120, 170), 40, -1e9)  # 170 % 16 != 0
        self.assertEqual(heat.shape, (1, 1, 120, 170))
        self.assertEqual(kp.shape, (40, 2))
        self.assertEqual(desc.shape, (40, 128))
        self.assertLess((desc.norm(dim=1) - 1).abs().max().item(), 1e-5)
        self.assertTrue(bool((sc[1:] <= sc[:-1]).all()))
        # scores are the heatmap values at the keypoints
        self.assertTrue(torch.equal(sc, heat[0, 0, kp[:, 1].long(), kp[:, 0].long()]))


class DiskDetection(unittest.TestCase):
    def heat(self):
        h = torch.zeros(1, 1, 30, 40)
        h[0, 0, 5, 7] = 3.0
        h[0, 0, 5, 6] = 2.5     # neighbour of the first peak: suppressed (5x5 window)
        h[0, 0, 6, 10] = 2.0    # 3 columns away from (5,7): its own window maximum
        h[0, 0, 20, 30] = 1.0
        h[0, 0, 25, 5] = 0.4
        return h

    def test_known_peaks_found_in_order(self):
        kp, sc = disk.detect(self.heat(), 10, 0.0)
        self.assertEqual(kp.tolist(), [[7, 5], [10, 6], [30, 20], [5, 25]])
        self.assertEqual(sc.tolist(), [3.0, 2.0, 1.0, 0.4000000059604645])

    def test_top_k_and_threshold(self):
        kp, _ = disk.detect(self.heat(), 2, 0.0)
        self.assertEqual(kp.tolist(), [[7, 5], [10, 6]])
        kp, _ = disk.detect(self.heat(), 10, 0.5)
        self.assertEqual(kp.tolist(), [[7, 5], [10, 6], [30, 20]])
        kp, _ = disk.detect(self.heat(), 0, 0.0)
        self.assertEqual(kp.shape, (0, 2))

    def test_descriptors_sampled_at_keypoints(self):
        model = disk.DISK().eval()
        dense = torch.randn(1, 128, 30, 40)
        heat = self.heat()
        model.dense = lambda image: (dense, heat)   # eager only: check the sampling
        kp, sc, desc, _ = model.forward(torch.zeros(1, 1, 30, 40), 10, 0.0)
        ref = dense[0, :, 5, 7] / dense[0, :, 5, 7].norm()
        self.assertLess((desc[0] - ref).abs().max().item(), 1e-6)
        ref = dense[0, :, 25, 5] / dense[0, :, 25, 5].norm()
        self.assertLess((desc[3] - ref).abs().max().item(), 1e-6)


class DiskExport(unittest.TestCase):
    def test_random_export_and_missing_weights(self):
        with tempfile.TemporaryDirectory() as tmp:
            r = subprocess.run([sys.executable, os.path.join(TOOLS, "export_disk.py"), "--out", tmp,
                                "--random", "--onnx-size", "160x96", "--onnx-top-k", "30"],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            scripted = torch.jit.load(os.path.join(tmp, "disk-random.pt"))
            torch.manual_seed(0)
            eager = disk.DISK().eval()
            img = torch.rand(1, 1, 96, 160)
            with torch.no_grad():
                for x, y in zip(eager(img, 30, 0.0), scripted(img, 30, 0.0)):
                    self.assertLess((x - y).abs().max().item(), 1e-5)
            import onnx
            onnx.checker.check_model(onnx.load(os.path.join(tmp, "disk-random.onnx")))
            r = subprocess.run([sys.executable, os.path.join(TOOLS, "export_disk.py"), "--out", tmp,
                                "--weights", os.path.join(tmp, "nope.pth")], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn("missing weights", r.stderr)


if __name__ == "__main__":
    unittest.main()
