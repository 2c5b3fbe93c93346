"""Exported ALIKED (tools/models/export_aliked.py): TorchScript equals the eager model, works
for any image size and top_k, ONNX passes onnx.checker; missing weights exit with code 2."""
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

from test_aliked import TIMES, euroc_image, require, shared_dir

torch.set_num_threads(2)
TOOLS = os.path.join(os.environ.get("DKVINS_SOURCE_DIR",
                                    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")),
                     "tools", "models")


class AlikedExport(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        require("models/aliked/aliked-t16.pth")
        cls.tmp = tempfile.TemporaryDirectory()
        r = subprocess.run([sys.executable, os.path.join(TOOLS, "export_aliked.py"), "--out", cls.tmp.name,
                            "--variant", "all", "--weights-dir",
                            os.path.join(shared_dir(), "models", "aliked")],
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError("export_aliked.py failed: " + r.stderr)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_files_written(self):
        for v in ["t16", "n16", "n32"]:
            for ext in ["pt", "onnx"]:
                self.assertTrue(os.path.isfile(os.path.join(self.tmp.name, "aliked-%s.%s" % (v, ext))))

    def test_torchscript_equals_eager(self):
        import aliked
        img = torch.from_numpy(euroc_image("cam0", TIMES[1]))[None, None]
        for v in ["t16", "n16", "n32"]:
            eager = aliked.load(v, os.path.join(shared_dir(), "models", "aliked", "aliked-%s.pth" % v))
            scripted = torch.jit.load(os.path.join(self.tmp.name, "aliked-%s.pt" % v))
            with torch.no_grad():
                a = eager(img, 700, 0.0)
                b = scripted(img, 700, 0.0)
            self.assertEqual(a[0].shape, (700, 2))
            self.assertEqual(a[2].shape[1], 64 if v == "t16" else 128)
            for x, y in zip(a, b):
                self.assertEqual(x.shape, y.shape)
                self.assertLess((x - y).abs().max().item(), 1e-5, v)

    def test_any_size_top_k_and_threshold(self):
        scripted = torch.jit.load(os.path.join(self.tmp.name, "aliked-t16.pt"))
        img = torch.from_numpy(euroc_image("cam1", TIMES[0]))[None, None]
        crop = img[:, :, 13:13 + 301, 7:7 + 417].contiguous()   # not multiples of 32
        with torch.no_grad():
            kp, sc, desc, sm = scripted(crop, 200, 0.0)
            self.assertEqual(sm.shape, (1, 1, 301, 417))
            self.assertEqual(kp.shape, (200, 2))
            self.assertTrue(bool((kp[:, 0] >= 0).all() and (kp[:, 0] <= 416).all()))
            self.assertTrue(bool((kp[:, 1] >= 0).all() and (kp[:, 1] <= 300).all()))
            self.assertTrue(bool((sc[1:] <= sc[:-1]).all()))
            self.assertLess((desc.norm(dim=1) - 1).abs().max().item(), 1e-5)
            kp2, sc2, _, _ = scripted(crop, 50, 0.0)
            self.assertEqual(kp2.shape[0], 50)
            kp3, sc3, _, _ = scripted(crop, 10000, 0.5)
            self.assertGreater(kp3.shape[0], 0)
            self.assertLess(kp3.shape[0], 10000)
            kp4, _, _, _ = scripted(crop, 10000, 0.2)
            self.assertLess(kp3.shape[0], kp4.shape[0])
            # DKD thresholds the score at the integer maximum; the returned score is read at
            # the refined sub-pixel position, so it can be somewhat lower
            self.assertGreater(sc3.min().item(), 0.25)
            with self.assertRaises(Exception):
                scripted(torch.zeros(1, 2, 64, 64), 10, 0.0)

    def test_onnx_valid(self):
        import onnx
        for v in ["t16", "n16", "n32"]:
            model = onnx.load(os.path.join(self.tmp.name, "aliked-%s.onnx" % v))
            onnx.checker.check_model(model)
            self.assertEqual([o.name for o in model.graph.output],
                             ["keypoints", "scores", "descriptors", "score_map"])
            ops = {n.op_type for n in model.graph.node}
            self.assertIn("GridSample", ops)

    def test_missing_weights_exit_code_2(self):
        with tempfile.TemporaryDirectory() as empty:
            r = subprocess.run([sys.executable, os.path.join(TOOLS, "export_aliked.py"), "--out", empty,
                                "--variant", "t16", "--weights-dir", empty], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("missing weights", r.stderr)


if __name__ == "__main__":
    unittest.main()
