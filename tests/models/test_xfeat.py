"""XFeat (tools/models/xfeat.py) against the authors' ONNX graph evaluated by onnx_numpy, on real
EuRoC V1_01 images; stereo consistency with the sensor.yaml calibration; export contracts."""
import os
import tempfile
import unittest

import numpy as np
import torch

import model_io
import onnx_numpy as on

SHARED_MODEL = model_io.shared_path('models', 'xfeat', 'xfeat_1024_640x360.onnx')
HAVE_SHARED = os.path.isfile(SHARED_MODEL) and os.path.isdir(model_io.shared_path('data', 'euroc_v101_micro'))
EXPORT_DIR = tempfile.mkdtemp(prefix='dkvins_xfeat_')


def portrait_crop(img):
    """The graph's fixed input is H=640 x W=360: the 752x480 EuRoC image rotated by 90 degrees and
    centre-cropped (no resampling, real image content)."""
    r = np.ascontiguousarray(np.rot90(img))
    y0, x0 = (r.shape[0] - 640) // 2, (r.shape[1] - 360) // 2
    return np.ascontiguousarray(r[y0:y0 + 640, x0:x0 + 360])


def rel_err(a, b):
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def assert_same_keypoints(tc, kp, sc, de, rk, rs, rd):
    """Same keypoint sets, scores and descriptors to 1e-4; near-equal scores may swap ranks, so
    only the last places may differ as sets (ties at the top-k cut)."""
    tc.assertEqual(kp.shape[0], rk.shape[0])
    mine = {tuple(np.round(p, 3)): i for i, p in enumerate(kp)}
    theirs = {tuple(np.round(p, 3)): i for i, p in enumerate(rk)}
    common = sorted(set(mine) & set(theirs))
    tc.assertGreaterEqual(len(common), len(rk) - 4)
    for k in set(mine) - set(theirs):
        tc.assertLess(abs(sc[mine[k]] - rs[-1]), 1e-4)
    ia = np.array([mine[k] for k in common])
    ib = np.array([theirs[k] for k in common])
    tc.assertLessEqual(np.abs(ia - ib).max(), 3)
    np.testing.assert_allclose(sc[ia], rs[ib], atol=1e-4)
    np.testing.assert_allclose(de[ia], rd[ib], atol=1e-4)


@unittest.skipUnless(HAVE_SHARED, 'needs ../shared/models/xfeat and ../shared/data/euroc_v101_micro')
class XFeatParityTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import xfeat
        torch.set_num_threads(1)
        cls.xfeat = xfeat
        cls.model = xfeat.xfeat_from_onnx(SHARED_MODEL)
        left, right, _ = model_io.euroc_pair(0)
        cls.left, cls.right = left, right
        cls.crop = portrait_crop(left)
        cls.names = {'resized': '/Resize_output_0',
                     'feats': '/net/block_fusion/block_fusion.2/Conv_output_0',
                     'logits': '/net/keypoint_head/keypoint_head.3/Conv_output_0',
                     'reliability': '/net/heatmap_head/heatmap_head.3/Sigmoid_output_0',
                     'heat': '/Reshape_1_output_0'}
        want = list(cls.names.values()) + ['keypoints', 'scores', 'descriptors']
        x = np.repeat(cls.crop[None, None], 3, axis=1)  # the graph wants 3 channels (it averages them)
        cls.ref = on.run_model(SHARED_MODEL, {'images': x}, want)

    def test_every_initializer_used_once(self):
        import onnx
        from onnx import numpy_helper
        g = onnx.load(SHARED_MODEL).graph
        weights = [i.name for i in g.initializer
                   if i.name.startswith(('net.', 'onnx::Conv')) and numpy_helper.to_array(i).size > 0]
        used = [n.input[k] for n in g.node if n.op_type == 'Conv' for k in (1, 2)]
        self.assertEqual(sorted(used), sorted(weights))
        self.assertEqual(len(used), len(set(used)))
        n_params = sum(p.numel() for p in self.model.parameters())
        n_onnx = sum(numpy_helper.to_array(i).size for i in g.initializer if i.name in set(used))
        self.assertEqual(n_params, n_onnx)

    def test_dense_outputs_equal_graph_tensors(self):
        import torch.nn.functional as F
        with torch.no_grad():
            img = torch.from_numpy(self.crop)[None, None]
            x = F.interpolate(img, size=[640, 352], mode='bilinear', align_corners=False)
            feats, logits, rel = self.model.net(x)
            heat = self.xfeat.keypoint_heat(logits)
        got = {'resized': x, 'feats': feats, 'logits': logits, 'reliability': rel, 'heat': heat}
        for k, name in self.names.items():
            ref = self.ref[name][:, :1] if k == 'resized' else self.ref[name]
            self.assertEqual(tuple(got[k].shape), ref.shape, k)
            # 1e-4 relative to the tensor's magnitude (logits reach ~30).
            self.assertLess(rel_err(got[k].numpy(), ref), 1e-4, k)

    def test_sparse_outputs_equal_graph_outputs(self):
        with torch.no_grad():
            kp, sc, de, smap = self.model(torch.from_numpy(self.crop)[None, None], 1024, 0.05)
        assert_same_keypoints(self, kp.numpy(), sc.numpy(), de.numpy(), self.ref['keypoints'],
                              self.ref['scores'], self.ref['descriptors'])
        self.assertEqual(tuple(smap.shape), (1, 1, 640, 360))

    def test_contract_on_euroc_size(self):
        with torch.no_grad():
            kp, sc, de, smap = self.model(torch.from_numpy(self.left)[None, None], 500, 0.05)
        self.assertEqual(kp.shape, (500, 2))
        self.assertEqual(de.shape, (500, 64))
        self.assertEqual(tuple(smap.shape), (1, 1, 480, 752))
        self.assertTrue(bool((sc[:-1] >= sc[1:]).all()))
        self.assertTrue(bool((sc > 0).all()))
        np.testing.assert_allclose(de.norm(dim=1).numpy(), 1.0, atol=1e-5)
        self.assertTrue(bool((kp[:, 0] >= 0).all() and (kp[:, 0] < 752).all() and (kp[:, 1] < 480).all()))
        # 752 is resized to 736: x coordinates scale by 752/736 (as XFeat does).
        self.assertGreater(kp[:, 0].max().item(), 736)
        with self.assertRaises(Exception):
            self.model(torch.zeros(1, 3, 64, 64), 10, 0.05)

    def test_stereo_descriptors_match_near_epipolar_lines(self):
        with torch.no_grad():
            k0, _, d0, _ = self.model(torch.from_numpy(self.left)[None, None], 1024, 0.05)
            k1, _, d1, _ = self.model(torch.from_numpy(self.right)[None, None], 1024, 0.05)
        sim = d0 @ d1.t()
        a, b = sim.argmax(1), sim.argmax(0)
        i0 = torch.nonzero(b[a] == torch.arange(len(a)))[:, 0]
        err = model_io.stereo_epipolar_error(k0[i0].numpy(), k1[a[i0]].numpy())
        self.assertGreater(len(i0), 300)
        self.assertGreater(float((err < 2.0).mean()), 0.6)  # measured 0.71 (pair 0)
        self.assertLess(float(np.median(err)), 1.5)

    def test_script_export_and_onnx_export(self):
        import export_xfeat
        import reference_outputs
        self.assertEqual(export_xfeat.main(['--out', EXPORT_DIR]), 0)
        scripted = torch.jit.load(os.path.join(EXPORT_DIR, 'xfeat.pt'))
        img = torch.from_numpy(self.left)[None, None]
        with torch.no_grad():
            a = self.model(img, 1024, 0.05)
            b = scripted(img, 1024, 0.05)
            c = scripted(torch.from_numpy(self.left[:333, :500].copy())[None, None], 200, 0.05)
        for x, y in zip(a, b):
            self.assertTrue(torch.equal(x, y))
        self.assertEqual(c[0].shape[0], 200)
        self.assertEqual(tuple(c[3].shape), (1, 1, 333, 500))
        # The exported ONNX (fixed 480x752, top-1024) evaluated by the interpreter equals TorchScript.
        outs = on.run_model(os.path.join(EXPORT_DIR, 'xfeat.onnx'), {'image': self.left[None, None]})
        assert_same_keypoints(self, outs['keypoints'], outs['scores'], outs['descriptors'],
                              b[0].numpy(), b[1].numpy(), b[2].numpy())
        self.assertLess(rel_err(outs['score_map'], b[3].numpy()), 1e-4)
        # Reference outputs for the C++ parity test round-trip through the binary format.
        png = os.path.join(model_io.shared_path('data', 'euroc_v101_micro', 'mav0', 'cam0', 'data'),
                           model_io.euroc_pair(0)[2])
        out = os.path.join(EXPORT_DIR, 'ref.bin')
        self.assertEqual(reference_outputs.main(['--model', os.path.join(EXPORT_DIR, 'xfeat.pt'),
                                                 '--image', png, '--out', out]), 0)
        t = model_io.read_tensors(out)
        self.assertEqual(len(t), 6)
        np.testing.assert_array_equal(t[1], self.left[None, None])
        np.testing.assert_allclose(t[2], b[0].numpy(), atol=1e-4)
        np.testing.assert_allclose(t[4], b[2].numpy(), atol=1e-4)

    def test_missing_weights_exit_code_2(self):
        import contextlib
        import io
        import export_xfeat
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            rc = export_xfeat.main(['--out', EXPORT_DIR, '--weights', '/nonexistent/xfeat.onnx'])
        self.assertEqual(rc, 2)
        self.assertIn('weights not found', err.getvalue())


if __name__ == '__main__':
    unittest.main()
