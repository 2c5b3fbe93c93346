"""LightGlue / LighterGlue (tools/models/lightglue.py): official state-dict layouts (random
weights), adaptive depth/width bookkeeping, permutation equivariance, and LighterGlue with the
real weights against the authors' ONNX graph (onnx_numpy) on XFeat keypoints of EuRoC V1_01."""
import os
import tempfile
import unittest

import numpy as np
import torch
import torch.nn.functional as F

import lightglue as lg
import model_io
import onnx_numpy as on

LG_ONNX = model_io.shared_path('models', 'xfeat', 'lighterglue_L3.onnx')
XF_ONNX = model_io.shared_path('models', 'xfeat', 'xfeat_1024_640x360.onnx')
HAVE_SHARED = os.path.isfile(LG_ONNX) and os.path.isfile(XF_ONNX) and \
    os.path.isdir(model_io.shared_path('data', 'euroc_v101_micro'))
SIZE = torch.tensor([640.0, 480.0])


def random_inputs(n, m, d, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(n, 2, generator=g) * SIZE, torch.rand(m, 2, generator=g) * SIZE,
            F.normalize(torch.randn(n, d, generator=g), dim=1), F.normalize(torch.randn(m, d, generator=g), dim=1))


def expected_keys(layout):
    inp, dim, n_layers, _ = lg.LAYOUTS[layout]
    keys = ['posenc.Wr.weight'] + (['input_proj.weight', 'input_proj.bias'] if inp != dim else [])
    for i in range(n_layers):
        for mod in ('self_attn.Wqkv', 'self_attn.out_proj', 'self_attn.ffn.0', 'self_attn.ffn.1',
                    'self_attn.ffn.3', 'cross_attn.to_qk', 'cross_attn.to_v', 'cross_attn.to_out',
                    'cross_attn.ffn.0', 'cross_attn.ffn.1', 'cross_attn.ffn.3'):
            keys += ['transformers.%d.%s.%s' % (i, mod, p) for p in ('weight', 'bias')]
        keys += ['log_assignment.%d.%s.%s' % (i, mod, p) for mod in ('matchability', 'final_proj')
                 for p in ('weight', 'bias')]
        if i < n_layers - 1:
            keys += ['token_confidence.%d.token.0.%s' % (i, p) for p in ('weight', 'bias')]
    return keys


def run(model, inputs, dc=-1.0, wc=-1.0, th=0.0):
    with torch.no_grad():
        return model(*inputs, SIZE, dc, wc, th)


class OfficialLayoutTest(unittest.TestCase):
    def test_state_dict_keys_and_shapes(self):
        for layout in ('superpoint', 'disk', 'aliked'):
            model = lg.make(layout)
            sd = model.state_dict()
            self.assertEqual(sorted(sd), sorted(expected_keys(layout)), layout)
            self.assertEqual(tuple(sd['posenc.Wr.weight'].shape), (32, 2))  # head dim 64 / 2
            self.assertEqual(tuple(sd['transformers.0.self_attn.Wqkv.weight'].shape), (768, 256))
            self.assertEqual(tuple(sd['log_assignment.8.matchability.weight'].shape), (1, 256))
            self.assertEqual(tuple(sd['token_confidence.7.token.0.weight'].shape), (1, 256))
        self.assertEqual(tuple(lg.make('disk').state_dict()['input_proj.weight'].shape), (256, 128))

    def test_release_file_round_trip(self):
        """Saved in the released files' old key layout ('self_attn.0.', 'matcher.' prefix, with the
        thresholds buffer), reloaded: identical outputs; wrong keys give a clear error."""
        torch.manual_seed(1)
        a = lg.make('aliked').eval()
        old = {}
        for k, v in a.state_dict().items():
            parts = k.split('.')
            if parts[0] == 'transformers':
                k = '.'.join([parts[2], parts[1]] + parts[3:])
            old['matcher.' + k] = v.clone()
        old['confidence_thresholds'] = a.confidence_thresholds.clone()
        path = os.path.join(tempfile.mkdtemp(prefix='dkvins_lg_'), 'aliked_lightglue.pth')
        torch.save(old, path)
        b = lg.load_state_dict_official(lg.make('aliked'), torch.load(path)).eval()
        x = random_inputs(120, 90, 128)
        ra, rb = run(a, x, 0.95, 0.99), run(b, x, 0.95, 0.99)
        self.assertTrue(torch.equal(ra[0], rb[0]) and torch.equal(ra[1], rb[1]))
        del old['matcher.posenc.Wr.weight']
        with self.assertRaisesRegex(KeyError, 'posenc.Wr.weight'):
            lg.load_state_dict_official(lg.make('aliked'), old)

    def test_permutation_permutes_matches(self):
        torch.manual_seed(2)
        model = lg.LightGlue(128, 256, 3, 4).eval()  # the disk layout, 3 layers (speed)
        k0, k1, d0, d1 = random_inputs(150, 130, 128, seed=3)
        p0, p1 = torch.randperm(150), torch.randperm(130)
        for dc, wc in ((-1.0, -1.0), (0.95, 0.99)):
            m, s, _ = run(model, (k0, k1, d0, d1), dc, wc)
            mp, sp, _ = run(model, (k0[p0], k1[p1], d0[p0], d1[p1]), dc, wc)
            self.assertGreater(len(m), 3)
            back = {(int(p0[i]), int(p1[j])): float(v) for (i, j), v in zip(mp.tolist(), sp)}
            orig = {(i, j): float(v) for (i, j), v in zip(m.tolist(), s)}
            self.assertEqual(set(back), set(orig))
            for k in orig:
                self.assertAlmostEqual(back[k], orig[k], places=4)

    def test_adaptive_off_equals_on_when_nothing_is_confident(self):
        torch.manual_seed(4)
        model = lg.LightGlue(256, 256, 4, 4).eval()  # the superpoint layout, 4 layers (speed)
        with torch.no_grad():
            for tc in model.token_confidence:
                tc.token[0].bias.fill_(-30.0)  # confidence ~0: never exit, never prune (Eq. 9-10)
        x = random_inputs(100, 110, 256, seed=5)
        a, b = run(model, x), run(model, x, 0.95, 0.99)
        self.assertTrue(torch.equal(a[0], b[0]) and torch.allclose(a[1], b[1]))
        self.assertEqual((int(a[2]), int(b[2])), (4, 4))

    def test_early_exit_equals_truncated_network(self):
        torch.manual_seed(6)
        full = lg.make('superpoint').eval()
        with torch.no_grad():
            full.token_confidence[0].token[0].bias.fill_(30.0)  # all confident after layer 0
        short = lg.LightGlue(256, 256, 1, 4).eval()
        sd = {k: v for k, v in full.state_dict().items()
              if k.startswith(('posenc', 'transformers.0.', 'log_assignment.0.'))}
        short.load_state_dict(sd)
        x = random_inputs(80, 70, 256, seed=7)
        m, s, layers = run(full, x, 0.95, -1.0)
        ms, ss, ls = run(short, x)
        self.assertEqual((int(layers), int(ls)), (1, 1))
        self.assertTrue(torch.equal(m, ms) and torch.allclose(s, ss))

    def test_width_pruning_keeps_index_bookkeeping(self):
        """Layer-0 matchability made to depend on the sign of one state channel: the pruned run
        equals running the remaining layers on the kept points by hand, mapped back."""
        torch.manual_seed(8)
        model = lg.LightGlue(128, 256, 4, 4).eval()  # the disk layout, 4 layers (speed)
        with torch.no_grad():
            ma = model.log_assignment[0].matchability
            ma.weight.zero_()
            ma.weight[0, 5] = 100.0
            ma.bias.zero_()
        x = random_inputs(90, 100, 128, seed=9)
        m, s, layers = run(model, x, -1.0, 0.9)
        with torch.no_grad():
            k0, k1, d0, d1 = x
            e0 = model.posenc(lg.normalize_keypoints(k0, SIZE)[None])
            e1 = model.posenc(lg.normalize_keypoints(k1, SIZE)[None])
            a, b = model.transformers[0](model.input_proj(d0[None]), model.input_proj(d1[None]), e0, e1)
            i0 = torch.nonzero(torch.sigmoid(a[0, :, 5] * 100.0) > 0.1)[:, 0]
            i1 = torch.nonzero(torch.sigmoid(b[0, :, 5] * 100.0) > 0.1)[:, 0]
            self.assertTrue(0 < len(i0) < 90 and 0 < len(i1) < 100)
            a, b, e0, e1 = a[:, i0], b[:, i1], e0[:, :, :, i0], e1[:, :, :, i1]
            for layer in model.transformers[1:]:
                a, b = layer(a, b, e0, e1)
            j0, j1, sc = lg.filter_matches(model.log_assignment[3](a, b), 0.0)
        self.assertEqual(int(layers), 4)
        self.assertTrue(torch.equal(m, torch.stack([i0[j0], i1[j1]], 1)))
        self.assertTrue(torch.allclose(s, sc))

    def test_script_and_bad_input(self):
        model = lg.LightGlue(128, 256, 3, 4).eval()  # the aliked layout, 3 layers (speed)
        scripted = torch.jit.script(model)
        x = random_inputs(60, 50, 128)
        for dc, wc in ((-1.0, -1.0), (0.95, 0.99)):
            a, b = run(model, x, dc, wc), run(scripted, x, dc, wc)
            self.assertTrue(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]) and torch.equal(a[2], b[2]))
        empty = run(scripted, (x[0][:0], x[1], x[2][:0], x[3]))
        self.assertEqual(tuple(empty[0].shape), (0, 2))
        with self.assertRaises(Exception):
            run(scripted, (x[0], x[1], x[2][:, :64], x[3]))

    def test_export_random_and_missing_weights(self):
        import contextlib
        import io
        import export_lightglue
        out = tempfile.mkdtemp(prefix='dkvins_lg_')
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            self.assertEqual(export_lightglue.main(['--out', out, '--layout', 'disk']), 2)
        self.assertIn('weights not found', err.getvalue())
        # TorchScript only here: the ONNX export of a 9-layer model takes about a minute
        # (the ONNX path is checked on LighterGlue below).
        self.assertEqual(export_lightglue.main(['--out', out, '--layout', 'superpoint', '--random',
                                                '--no-onnx']), 0)
        scripted = torch.jit.load(os.path.join(out, 'lightglue-superpoint-random.pt'))
        torch.manual_seed(0)
        ref = lg.make('superpoint').eval()
        x = random_inputs(40, 30, 256)
        a, b = run(ref, x, 0.95, 0.99), run(scripted, x, 0.95, 0.99)
        self.assertTrue(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]))


@unittest.skipUnless(HAVE_SHARED, 'needs ../shared/models/xfeat and ../shared/data/euroc_v101_micro')
class LighterGlueRealWeightsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import xfeat
        torch.set_num_threads(1)
        cls.model = lg.lighterglue_from_onnx(LG_ONNX)
        ext = xfeat.xfeat_from_onnx(XF_ONNX)
        left, right, cls.name = model_io.euroc_pair(10)
        with torch.no_grad():
            cls.k0, _, cls.d0, _ = ext(torch.from_numpy(left)[None, None], 512, 0.05)
            cls.k1, _, cls.d1, _ = ext(torch.from_numpy(right)[None, None], 512, 0.05)
        cls.size = torch.tensor([752.0, 480.0])

    def match(self, model, th=0.1, k0=None, k1=None, d0=None, d1=None):
        args = (self.k0 if k0 is None else k0, self.k1 if k1 is None else k1,
                self.d0 if d0 is None else d0, self.d1 if d1 is None else d1)
        with torch.no_grad():
            return model(*args, self.size, 0.95, 0.99, th)

    def test_every_onnx_weight_used(self):
        n_onnx = sum(a.size for k, a in on.initializers(on.load(LG_ONNX)).items()
                     if k.startswith(('net.', 'onnx::MatMul')))
        used = sum(p.numel() for k, p in self.model.named_parameters()
                   if not k.startswith('token_confidence.') and
                   not (k.startswith('log_assignment.') and not k.startswith('log_assignment.2.')))
        self.assertEqual(used, n_onnx)
        self.assertFalse(self.model.adaptive)

    def test_equals_onnx_graph(self):
        m, s, layers = self.match(self.model, th=-1.0)  # the graph keeps every mutual match
        feeds = {'kpts0': lg.normalize_keypoints(self.k0, self.size)[None].numpy(),
                 'kpts1': lg.normalize_keypoints(self.k1, self.size)[None].numpy(),
                 'desc0': self.d0[None].numpy(), 'desc1': self.d1[None].numpy()}
        ref = on.run_model(LG_ONNX, feeds)
        self.assertEqual(int(layers), 3)
        np.testing.assert_array_equal(m.numpy(), ref['matches'])
        np.testing.assert_allclose(s.numpy(), ref['scores'], atol=1e-4)

    def test_stereo_matches_near_epipolar_lines(self):
        m, s, _ = self.match(self.model)
        err = model_io.stereo_epipolar_error(self.k0[m[:, 0]].numpy(), self.k1[m[:, 1]].numpy())
        self.assertGreater(len(m), 150)
        self.assertGreater(float((err < 2.0).mean()), 0.7)  # measured ~0.8 on V1_01 pairs
        self.assertTrue(bool((s > 0.1).all()))

    def test_same_image_permuted_recovers_permutation(self):
        p = torch.randperm(len(self.k0), generator=torch.Generator().manual_seed(0))
        m, _, _ = self.match(self.model, 0.1, self.k0, self.k0[p], self.d0, self.d0[p])
        inv = torch.argsort(p)
        self.assertGreater(len(m), 0.9 * len(self.k0))
        self.assertGreater(float((inv[m[:, 0]] == m[:, 1]).float().mean()), 0.99)

    def test_export_script_onnx_and_reference(self):
        import export_lightglue
        out = tempfile.mkdtemp(prefix='dkvins_lg_')
        self.assertEqual(export_lightglue.main(['--out', out]), 0)
        scripted = torch.jit.load(os.path.join(out, 'lighterglue-xfeat.pt'))
        a, b = self.match(self.model), self.match(scripted)
        self.assertTrue(torch.equal(a[0], b[0]) and torch.equal(a[1], b[1]) and torch.equal(a[2], b[2]))
        ref = on.run_model(os.path.join(out, 'lighterglue-xfeat.onnx'),
                           {'kpts0': self.k0.numpy(), 'kpts1': self.k1.numpy(), 'desc0': self.d0.numpy(),
                            'desc1': self.d1.numpy(), 'image_size': self.size.numpy()})
        np.testing.assert_array_equal(ref['matches'], a[0].numpy())
        np.testing.assert_allclose(ref['scores'], a[1].numpy(), atol=1e-4)


HEADS = os.path.join(os.environ.get('DKVINS_BINARY_DIR', ''), 'models', 'lighterglue-xfeat-heads.pt')
TUM_PHOTOS = model_io.shared_path('data', 'photos', 'assets', 'tum')
KEPT_ON_ANOTHER_SCENE = 0.9  # measured 93.3 % (284 full-depth matches; exit after layer 1), as on the slice


@unittest.skipUnless(HAVE_SHARED, 'needs ../shared/models/xfeat and ../shared/data/euroc_v101_micro')
class LighterGlueHeadsTest(unittest.TestCase):
    """The adaptive heads trained by train_lighterglue_heads.py on odd frames of the slice, checked
    on the stereo pair of frame 10 (held out, but a near-identical view of the same static scene) and
    on a pair of another real scene (TUM RGB-D frames 0 and 2, never trained on): they change nothing
    with adaptivity off, exit early and keep the matches with it on, and survive TorchScript."""
    setUpClass = classmethod(LighterGlueRealWeightsTest.setUpClass.__func__)
    match = LighterGlueRealWeightsTest.match

    def test_training_writes_loadable_heads(self):
        import train_lighterglue_heads as tr
        out = tempfile.mkdtemp(prefix='dkvins_lgh_')
        self.assertEqual(tr.main(['--out', out, '--frames', '6', '--steps', '3', '--batch', '2']), 0)
        model = lg.lighterglue_from_onnx(LG_ONNX, os.path.join(out, tr.HEADS_FILE))
        self.assertTrue(model.adaptive)
        bad = os.path.join(out, 'bad.pt')
        torch.save({'token_confidence.0.token.0.weight': torch.zeros(1, 96)}, bad)
        with self.assertRaises(KeyError):
            lg.lighterglue_from_onnx(LG_ONNX, bad)

    @unittest.skipUnless(os.path.isfile(HEADS), 'heads not built (cmake --build BUILD --target models)')
    def test_built_heads_exit_early_and_keep_matches(self):
        heads = lg.lighterglue_from_onnx(LG_ONNX, HEADS)
        with torch.no_grad():
            full = heads(self.k0, self.k1, self.d0, self.d1, self.size, -1.0, -1.0, 0.1)
        plain = self.match(self.model)  # no heads: adaptivity inert, 3 layers
        self.assertTrue(torch.equal(full[0], plain[0]) and torch.equal(full[1], plain[1]))
        ad = self.match(heads)
        self.assertLess(int(ad[2]), 3)
        kept = set(map(tuple, ad[0].tolist())) & set(map(tuple, full[0].tolist()))
        self.assertGreater(len(kept), 0.9 * len(full[0]))   # measured 98 % on held-out pairs
        self.assertGreater(len(ad[0]), 0.9 * len(full[0]))
        scripted = torch.jit.script(heads)
        sc = self.match(scripted)
        self.assertTrue(torch.equal(sc[0], ad[0]) and torch.equal(sc[2], ad[2]))

    @unittest.skipUnless(os.path.isfile(HEADS) and os.path.isdir(TUM_PHOTOS),
                         'heads not built, or ../shared/data/photos/assets/tum missing')
    def test_built_heads_keep_matches_on_another_scene(self):
        import xfeat
        names = sorted(f for f in os.listdir(TUM_PHOTOS) if f.endswith('.png'))
        ext = xfeat.xfeat_from_onnx(XF_ONNX)
        kd = []
        for n in (names[0], names[2]):
            img = model_io.load_gray(os.path.join(TUM_PHOTOS, n))
            with torch.no_grad():
                k, _, d, _ = ext(torch.from_numpy(img)[None, None], 512, 0.05)
            kd.append((k, d))
        size = torch.tensor([float(img.shape[1]), float(img.shape[0])])
        heads = lg.lighterglue_from_onnx(LG_ONNX, HEADS)
        with torch.no_grad():
            full = heads(kd[0][0], kd[1][0], kd[0][1], kd[1][1], size, -1.0, -1.0, 0.1)
            ad = heads(kd[0][0], kd[1][0], kd[0][1], kd[1][1], size, 0.95, 0.99, 0.1)
        kept = set(map(tuple, ad[0].tolist())) & set(map(tuple, full[0].tolist()))
        print('TUM pair: %d matches at full depth, %d adaptive (%d layers), %.1f %% of the full ones kept'
              % (len(full[0]), len(ad[0]), int(ad[2]), 100.0 * len(kept) / max(len(full[0]), 1)))
        self.assertGreater(len(full[0]), 50)
        self.assertGreater(len(kept), KEPT_ON_ANOTHER_SCENE * len(full[0]))


if __name__ == '__main__':
    unittest.main()
