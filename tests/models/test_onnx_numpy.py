"""Each operator of tools/models/onnx_numpy.py against torch (or numpy where torch has no
equivalent) on random inputs, plus a small exported graph end to end."""
import io
import unittest

import numpy as np
import onnx
import torch
import torch.nn.functional as F

import onnx_numpy as on

RNG = np.random.default_rng(0)


def rand(*shape):
    return RNG.standard_normal(shape).astype(np.float32)


def t(a):
    return torch.from_numpy(np.ascontiguousarray(a))


class ConvPoolTest(unittest.TestCase):
    def test_conv(self):
        x, w, b = rand(2, 6, 13, 11), rand(8, 6, 3, 3), rand(8)
        for stride, pad in ((1, 1), (2, 1), (1, 0), (2, 0)):
            ref = F.conv2d(t(x), t(w), t(b), stride=stride, padding=pad).numpy()
            got = on.run_node('Conv', [x, w, b], {'pads': [pad] * 4, 'strides': [stride] * 2})[0]
            np.testing.assert_allclose(got, ref, atol=1e-4)

    def test_conv_group_dilation_1x1(self):
        x, w = rand(1, 4, 9, 10), rand(6, 2, 3, 3)
        ref = F.conv2d(t(x), t(w), None, padding=2, dilation=2, groups=2).numpy()
        got = on.run_node('Conv', [x, w], {'pads': [2] * 4, 'dilations': [2, 2], 'group': 2})[0]
        np.testing.assert_allclose(got, ref, atol=1e-4)
        w1 = rand(5, 4, 1, 1)
        np.testing.assert_allclose(on.run_node('Conv', [x, w1], {})[0], F.conv2d(t(x), t(w1)).numpy(),
                                   atol=1e-4)

    def test_max_pool_nms_window(self):
        x = rand(1, 1, 17, 23)
        ref = F.max_pool2d(t(x), 5, stride=1, padding=2).numpy()
        got = on.run_node('MaxPool', [x], {'kernel_shape': [5, 5], 'pads': [2] * 4, 'strides': [1, 1]})[0]
        np.testing.assert_array_equal(got, ref)

    def test_average_pool(self):
        x = rand(1, 2, 16, 12)
        ref = F.avg_pool2d(t(x), 4, stride=4).numpy()
        got = on.run_node('AveragePool', [x], {'kernel_shape': [4, 4], 'strides': [4, 4]})[0]
        np.testing.assert_allclose(got, ref, atol=1e-6)
        ref = F.avg_pool2d(t(x), 3, stride=1, padding=1, count_include_pad=False).numpy()
        got = on.run_node('AveragePool', [x], {'kernel_shape': [3, 3], 'pads': [1] * 4})[0]
        np.testing.assert_allclose(got, ref, atol=1e-6)


class ResampleTest(unittest.TestCase):
    def test_resize_linear_half_pixel(self):
        x = rand(1, 3, 20, 30)
        for size in ((20, 28), (10, 15), (40, 45), (7, 33)):
            ref = F.interpolate(t(x), size=size, mode='bilinear', align_corners=False).numpy()
            got = on.run_node('Resize', [x, None, None, np.array((1, 3) + size)],
                              {'mode': 'linear', 'coordinate_transformation_mode': 'half_pixel'})[0]
            np.testing.assert_allclose(got, ref, atol=1e-5)

    def test_grid_sample(self):
        x = rand(2, 3, 9, 13)
        grid = RNG.uniform(-1.2, 1.2, (2, 5, 7, 2)).astype(np.float32)
        for mode, tmode in (('linear', 'bilinear'), ('nearest', 'nearest'), ('cubic', 'bicubic')):
            for ac in (0, 1):
                ref = F.grid_sample(t(x), t(grid), mode=tmode, padding_mode='zeros', align_corners=bool(ac)).numpy()
                got = on.run_node('GridSample', [x, grid], {'mode': mode, 'align_corners': ac})[0]
                np.testing.assert_allclose(got, ref, atol=1e-5, err_msg='%s ac=%d' % (mode, ac))


class ElementwiseTest(unittest.TestCase):
    def test_unary(self):
        x = rand(4, 5)
        ref = {'Relu': torch.relu, 'Sigmoid': torch.sigmoid, 'Erf': torch.erf, 'Neg': torch.neg,
               'Exp': torch.exp, 'Sin': torch.sin, 'Cos': torch.cos}
        for op, fn in ref.items():
            np.testing.assert_allclose(on.run_node(op, [x], {})[0], fn(t(x)).numpy(), atol=1e-6, err_msg=op)
        xp = np.abs(x) + 0.1
        np.testing.assert_allclose(on.run_node('Log', [xp], {})[0], np.log(xp), rtol=1e-6)
        np.testing.assert_allclose(on.run_node('Sqrt', [xp], {})[0], np.sqrt(xp), rtol=1e-6)

    def test_binary_broadcast(self):
        a, b = rand(3, 1, 4), rand(2, 1)
        for op, fn in (('Add', torch.add), ('Sub', torch.sub), ('Mul', torch.mul), ('Div', torch.div)):
            np.testing.assert_allclose(on.run_node(op, [a, b], {})[0], fn(t(a), t(b)).numpy(), rtol=1e-6)
        np.testing.assert_array_equal(on.run_node('Greater', [a, b], {})[0], (t(a) > t(b)).numpy())
        np.testing.assert_array_equal(on.run_node('Div', [np.array([7, -7]), np.array([2, 2])], {})[0], [3, -3])
        m1, m2 = rand(2, 3, 4, 5), rand(5, 6)
        np.testing.assert_allclose(on.run_node('MatMul', [m1, m2], {})[0], (t(m1) @ t(m2)).numpy(), atol=1e-5)
        np.testing.assert_allclose(on.run_node('Pow', [np.abs(a), np.float32(2.0)], {})[0], np.abs(a) ** 2, rtol=1e-6)

    def test_logic_where_clip_cast(self):
        a, b = rand(6) > 0, rand(6) > 0
        np.testing.assert_array_equal(on.run_node('And', [a, b], {})[0], a & b)
        np.testing.assert_array_equal(on.run_node('Not', [a], {})[0], ~a)
        x = rand(6)
        np.testing.assert_array_equal(on.run_node('Where', [a, x, np.float32(-1)], {})[0], np.where(a, x, -1))
        np.testing.assert_allclose(on.run_node('Clip', [x, np.float32(-0.2), None], {})[0],
                                   torch.clamp(t(x), min=-0.2).numpy())
        self.assertEqual(on.run_node('Cast', [x], {'to': 7})[0].dtype, np.int64)
        np.testing.assert_array_equal(on.run_node('Equal', [np.array([1, 2]), np.array([1, 3])], {})[0], [True, False])


class NormalisationTest(unittest.TestCase):
    def test_softmax_log_softmax(self):
        x = rand(2, 7, 5) * 5
        for axis in (1, 2, -1):
            np.testing.assert_allclose(on.run_node('Softmax', [x], {'axis': axis})[0],
                                       torch.softmax(t(x), axis).numpy(), atol=1e-6)
            np.testing.assert_allclose(on.run_node('LogSoftmax', [x], {'axis': axis})[0],
                                       torch.log_softmax(t(x), axis).numpy(), atol=1e-5)

    def test_layer_and_instance_norm(self):
        x, g, b = rand(3, 4, 10), rand(10), rand(10)
        np.testing.assert_allclose(on.run_node('LayerNormalization', [x, g, b], {'axis': -1, 'epsilon': 1e-5})[0],
                                   F.layer_norm(t(x), (10,), t(g), t(b), 1e-5).numpy(), atol=1e-5)
        y = rand(2, 3, 6, 7)
        s, c = rand(3), rand(3)
        np.testing.assert_allclose(on.run_node('InstanceNormalization', [y, s, c], {'epsilon': 1e-5})[0],
                                   F.instance_norm(t(y), weight=t(s), bias=t(c), eps=1e-5).numpy(), atol=1e-5)

    def test_reductions(self):
        x = rand(2, 3, 4)
        ax = np.array([1])
        np.testing.assert_allclose(on.run_node('ReduceMean', [x, ax], {'keepdims': 1})[0],
                                   t(x).mean(1, keepdim=True).numpy(), atol=1e-6)
        np.testing.assert_allclose(on.run_node('ReduceL2', [x, np.array([-1])], {'keepdims': 1})[0],
                                   t(x).norm(dim=-1, keepdim=True).numpy(), atol=1e-6)
        np.testing.assert_allclose(on.run_node('ReduceSum', [x, ax], {'keepdims': 0})[0], t(x).sum(1).numpy(), atol=1e-5)
        np.testing.assert_allclose(on.run_node('ReduceMax', [x], {'axes': [2], 'keepdims': 0})[0], t(x).amax(2).numpy())
        self.assertEqual(float(on.run_node('ReduceMax', [x], {'keepdims': 0})[0]), float(x.max()))


class IndexingTest(unittest.TestCase):
    def test_gathers(self):
        x = rand(4, 5, 6)
        idx = np.array([[0, -1], [2, 3]])
        np.testing.assert_array_equal(on.run_node('Gather', [x, idx], {'axis': 1})[0],
                                      x[:, [[0, 4], [2, 3]]])
        ie = RNG.integers(0, 5, (4, 3, 6))
        np.testing.assert_array_equal(on.run_node('GatherElements', [x, ie], {'axis': 1})[0],
                                      torch.gather(t(x), 1, t(ie)).numpy())
        ind = np.array([[0, 1], [3, 4]])
        np.testing.assert_array_equal(on.run_node('GatherND', [x, ind], {})[0], x[[0, 3], [1, 4]])

    def test_nonzero_topk(self):
        m = rand(5, 6) > 0.5
        np.testing.assert_array_equal(on.run_node('NonZero', [m], {})[0], torch.nonzero(t(m)).numpy().T)
        x = rand(3, 10)
        v, i = on.run_node('TopK', [x, np.array([4])], {'axis': -1, 'largest': 1})
        tv, ti = torch.topk(t(x), 4, dim=-1)
        np.testing.assert_array_equal(v, tv.numpy())
        np.testing.assert_array_equal(i, ti.numpy())
        v, i = on.run_node('TopK', [x, np.array([3])], {'axis': 1, 'largest': 0})
        np.testing.assert_array_equal(v, torch.topk(t(x), 3, largest=False).values.numpy())
        # Ties: the lower index first (spec), whatever the direction.
        tie = np.array([1.0, 3.0, 3.0, 2.0, 3.0], np.float32)
        self.assertEqual(on.run_node('TopK', [tie, np.array([3])], {'axis': 0})[1].tolist(), [1, 2, 4])
        self.assertEqual(on.run_node('TopK', [-tie, np.array([3])], {'axis': 0, 'largest': 0})[1].tolist(), [1, 2, 4])

    def test_shape_ops(self):
        x = rand(2, 3, 4)
        np.testing.assert_array_equal(on.run_node('Reshape', [x, np.array([0, -1])], {})[0], x.reshape(2, 12))
        np.testing.assert_array_equal(on.run_node('Transpose', [x], {'perm': [2, 0, 1]})[0], x.transpose(2, 0, 1))
        self.assertEqual(on.run_node('Unsqueeze', [x, np.array([0, -1])], {})[0].shape, (1, 2, 3, 4, 1))
        self.assertEqual(on.run_node('Squeeze', [x[:, :1], np.array([1])], {})[0].shape, (2, 4))
        self.assertEqual(on.run_node('Squeeze', [x[None, :, :1]], {})[0].shape, (2, 4))
        np.testing.assert_array_equal(on.run_node('Shape', [x], {})[0], [2, 3, 4])
        np.testing.assert_array_equal(on.run_node('Concat', [x, x], {'axis': -1})[0], np.concatenate([x, x], -1))
        self.assertEqual(on.run_node('Expand', [rand(3, 1), np.array([2, 1, 5])], {})[0].shape, (2, 3, 5))
        big = -(2 ** 63) + 1  # INT64_MIN + 1, as exporters write "to the start"
        np.testing.assert_array_equal(
            on.run_node('Slice', [x, np.array([-1]), np.array([big]), np.array([-1]), np.array([-1])], {})[0],
            x[..., ::-1])
        np.testing.assert_array_equal(on.run_node('Slice', [x, np.array([1]), np.array([10**9]), np.array([1])], {})[0],
                                      x[:, 1:])
        parts = on.run_node('Split', [x, np.array([1, 3])], {'axis': 2}, 2)
        np.testing.assert_array_equal(parts[1], x[:, :, 1:])
        np.testing.assert_array_equal(on.run_node('Pad', [x, np.array([0, 1, 0, 0, 2, 1])], {})[0],
                                      F.pad(t(x), (0, 1, 1, 2)).numpy())
        np.testing.assert_array_equal(on.run_node('Range', [np.int64(2), np.int64(9), np.int64(3)], {})[0], [2, 5, 8])
        self.assertEqual(on.run_node('ConstantOfShape', [np.array([2, 3])], {'value': np.array([1.5], np.float32)})[0].sum(), 9)

    def test_scatter_argmax(self):
        x = np.zeros((3, 4), np.float32)
        got = on.run_node('ScatterND', [x, np.array([[0, 1], [2, 3]]), np.array([5.0, 7.0], np.float32)], {})[0]
        self.assertEqual((got[0, 1], got[2, 3], got.sum()), (5.0, 7.0, 12.0))
        y = rand(3, 6)
        np.testing.assert_array_equal(on.run_node('ArgMax', [y], {'axis': 1, 'keepdims': 0})[0], t(y).argmax(1).numpy())


class GraphTest(unittest.TestCase):
    def test_exported_module_end_to_end(self):
        """A small conv/attention/gather network exported by torch runs identically here."""
        class Net(torch.nn.Module):
            def __init__(self):
                super().__init__()
                self.c = torch.nn.Conv2d(1, 8, 3, 2, 1)
                self.ln = torch.nn.LayerNorm(8)

            def forward(self, x, pts):
                f = torch.relu(self.c(x))
                g = F.grid_sample(f, pts, mode='bilinear', align_corners=False)[0, :, 0].t()
                g = self.ln(g)
                a = torch.softmax(g @ g.t() / 8 ** 0.5, -1) @ g
                keep = torch.nonzero(a[:, 0] > 0)[:, 0]
                return F.gelu(a)[keep], torch.topk(a[:, 1], 3)[1]
        torch.manual_seed(0)
        net = Net().eval()
        x, pts = torch.rand(1, 1, 32, 24), torch.rand(1, 1, 20, 2) * 2 - 1
        buf = io.BytesIO()
        torch.onnx.export(net, (x, pts), buf, input_names=['x', 'pts'], opset_version=16)
        model = onnx.load_from_string(buf.getvalue())
        outs = on.run_model(model, {'x': x.numpy(), 'pts': pts.numpy()})
        with torch.no_grad():
            ref = net(x, pts)
        for got, r in zip(outs.values(), ref):
            np.testing.assert_allclose(got, r.numpy(), atol=1e-5)

    def test_unknown_operator_is_named(self):
        with self.assertRaisesRegex(NotImplementedError, 'Foo'):
            on.run_node('Foo', [], {})


if __name__ == '__main__':
    unittest.main()
