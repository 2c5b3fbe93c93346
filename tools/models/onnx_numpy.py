"""A small numpy interpreter of ONNX graphs, the trusted reference for the model parity tests.

Only the operators used by the XFeat and LighterGlue graphs in ../shared/models/xfeat are
implemented, each written from the ONNX operator specification (https://onnx.ai/onnx/operators/)
for the opset versions those graphs use (17 and 20). No ONNX Runtime is available here.

    outs = run_model(model_or_path, {"images": arr}, want=["keypoints", "/net/Add_output_0"])

returns the requested values (graph outputs or any internal tensor name); with want=None, the
graph outputs.
"""
import math

import numpy as np
import onnx
from onnx import numpy_helper

_ONNX_TO_NP = {1: np.float32, 2: np.uint8, 3: np.int8, 5: np.int16, 6: np.int32, 7: np.int64,
               9: np.bool_, 10: np.float16, 11: np.float64}


def _attrs(node):
    out = {}
    for a in node.attribute:
        v = onnx.helper.get_attribute_value(a)
        if isinstance(v, bytes):
            v = v.decode()
        elif isinstance(v, onnx.TensorProto):
            v = numpy_helper.to_array(v)
        out[a.name] = v
    return out


def _axis(a, rank):
    return a + rank if a < 0 else a


# ---------------------------------------------------------------- convolution and pooling
def conv(x, w, b=None, pads=(0, 0, 0, 0), strides=(1, 1), dilations=(1, 1), group=1):
    """Conv (2-D): out[n,o,y,x] = b[o] + sum_{c,ky,kx} w[o,c,ky,kx] * xpad[n,c,y*s+ky*d,x*s+kx*d]."""
    n, c, h, wd = x.shape
    o, cg, kh, kw = w.shape
    xp = np.pad(x, ((0, 0), (0, 0), (pads[0], pads[2]), (pads[1], pads[3])))
    oh = (xp.shape[2] - dilations[0] * (kh - 1) - 1) // strides[0] + 1
    ow = (xp.shape[3] - dilations[1] * (kw - 1) - 1) // strides[1] + 1
    out = np.zeros((n, o, oh, ow), dtype=np.float32)
    og = o // group
    for g in range(group):
        xg = xp[:, g * cg:(g + 1) * cg]
        wg = w[g * og:(g + 1) * og]
        for ky in range(kh):
            for kx in range(kw):
                y0, x0 = ky * dilations[0], kx * dilations[1]
                patch = xg[:, :, y0:y0 + strides[0] * (oh - 1) + 1:strides[0],
                           x0:x0 + strides[1] * (ow - 1) + 1:strides[1]]
                out[:, g * og:(g + 1) * og] += np.einsum('oc,nchw->nohw', wg[:, :, ky, kx], patch,
                                                         optimize=True)
    if b is not None:
        out += b.reshape(1, -1, 1, 1)
    return out


def _pool(x, kernel, strides, pads, pad_value):
    xp = np.pad(x, ((0, 0), (0, 0), (pads[0], pads[2]), (pads[1], pads[3])),
                constant_values=pad_value)
    win = np.lib.stride_tricks.sliding_window_view(xp, kernel, axis=(2, 3))
    return win[:, :, ::strides[0], ::strides[1]]


def max_pool(x, kernel_shape, strides=(1, 1), pads=(0, 0, 0, 0)):
    """MaxPool (ceil_mode 0, dilation 1); padded cells never win (padded with -inf)."""
    return _pool(x, kernel_shape, strides, pads, -np.inf).max(axis=(-2, -1)).astype(x.dtype)


def average_pool(x, kernel_shape, strides=(1, 1), pads=(0, 0, 0, 0), count_include_pad=0):
    win = _pool(x, kernel_shape, strides, pads, 0.0)
    s = win.sum(axis=(-2, -1))
    if count_include_pad or not any(pads):
        return (s / (kernel_shape[0] * kernel_shape[1])).astype(x.dtype)
    ones = _pool(np.ones_like(x), kernel_shape, strides, pads, 0.0).sum(axis=(-2, -1))
    return (s / ones).astype(x.dtype)


# ---------------------------------------------------------------- resampling
def _linear_axis(x, axis, out_size):
    """1-D linear resize, half_pixel: src = (dst + 0.5) / scale - 0.5, neighbours clamped to the edge."""
    in_size = x.shape[axis]
    scale = out_size / in_size
    src = (np.arange(out_size, dtype=np.float64) + 0.5) / scale - 0.5
    src = np.clip(src, 0, in_size - 1)
    i0 = np.floor(src).astype(np.int64)
    i1 = np.minimum(i0 + 1, in_size - 1)
    t = (src - i0).astype(np.float32)
    shape = [1] * x.ndim
    shape[axis] = out_size
    t = t.reshape(shape)
    return np.take(x, i0, axis=axis) * (1 - t) + np.take(x, i1, axis=axis) * t


def resize_linear(x, sizes, coordinate_transformation_mode='half_pixel'):
    assert coordinate_transformation_mode == 'half_pixel', coordinate_transformation_mode
    y = x
    for ax in range(x.ndim):
        if sizes[ax] != x.shape[ax]:
            y = _linear_axis(y, ax, int(sizes[ax]))
    return y.astype(x.dtype)


def _cubic_weights(t, a=-0.75):
    """Keys cubic convolution weights for the taps at offsets -1, 0, 1, 2 of fractional t."""
    def w_near(d):  # |d| <= 1
        return ((a + 2) * d - (a + 3)) * d * d + 1

    def w_far(d):  # 1 < |d| < 2
        return ((a * d - 5 * a) * d + 8 * a) * d - 4 * a
    return [w_far(t + 1), w_near(t), w_near(1 - t), w_far(2 - t)]


def grid_sample(x, grid, mode='linear', padding_mode='zeros', align_corners=0):
    """GridSample (opset 20, 2-D), zeros padding: out-of-image taps contribute 0."""
    assert padding_mode == 'zeros', padding_mode
    mode = {'bilinear': 'linear', 'bicubic': 'cubic'}.get(mode, mode)  # opset 16 names
    n, c, h, w = x.shape
    gx, gy = grid[..., 0].astype(np.float64), grid[..., 1].astype(np.float64)
    if align_corners:
        fx, fy = (gx + 1) / 2 * (w - 1), (gy + 1) / 2 * (h - 1)
    else:
        fx, fy = ((gx + 1) * w - 1) / 2, ((gy + 1) * h - 1) / 2
    out = np.zeros((n, c) + grid.shape[1:3], dtype=np.float64)

    def tap(b, yi, xi):
        ok = (yi >= 0) & (yi < h) & (xi >= 0) & (xi < w)
        v = x[b][:, np.clip(yi, 0, h - 1), np.clip(xi, 0, w - 1)].astype(np.float64)
        return v * ok
    for b in range(n):
        if mode == 'nearest':
            xi, yi = np.rint(fx[b]).astype(np.int64), np.rint(fy[b]).astype(np.int64)
            out[b] = tap(b, yi, xi)
        elif mode == 'linear':
            x0, y0 = np.floor(fx[b]).astype(np.int64), np.floor(fy[b]).astype(np.int64)
            tx, ty = fx[b] - x0, fy[b] - y0
            out[b] = (tap(b, y0, x0) * (1 - tx) * (1 - ty) + tap(b, y0, x0 + 1) * tx * (1 - ty)
                      + tap(b, y0 + 1, x0) * (1 - tx) * ty + tap(b, y0 + 1, x0 + 1) * tx * ty)
        elif mode == 'cubic':
            x0, y0 = np.floor(fx[b]).astype(np.int64), np.floor(fy[b]).astype(np.int64)
            wx, wy = _cubic_weights(fx[b] - x0), _cubic_weights(fy[b] - y0)
            for j in range(4):
                for i in range(4):
                    out[b] += tap(b, y0 + j - 1, x0 + i - 1) * (wx[i] * wy[j])
        else:
            raise ValueError('GridSample mode ' + mode)
    return out.astype(x.dtype)


# ---------------------------------------------------------------- normalisation and activations
def softmax(x, axis=-1):
    e = np.exp(x - x.max(axis=axis, keepdims=True))
    return (e / e.sum(axis=axis, keepdims=True)).astype(x.dtype)


def log_softmax(x, axis=-1):
    s = x - x.max(axis=axis, keepdims=True)
    return (s - np.log(np.exp(s).sum(axis=axis, keepdims=True))).astype(x.dtype)


def layer_norm(x, scale, bias, axis=-1, epsilon=1e-5):
    axes = tuple(range(_axis(axis, x.ndim), x.ndim))
    mu = x.mean(axis=axes, keepdims=True)
    var = ((x - mu) ** 2).mean(axis=axes, keepdims=True)
    y = (x - mu) / np.sqrt(var + epsilon) * scale
    return (y + bias if bias is not None else y).astype(x.dtype)


def instance_norm(x, scale, bias, epsilon=1e-5):
    axes = tuple(range(2, x.ndim))
    mu = x.mean(axis=axes, keepdims=True)
    var = ((x - mu) ** 2).mean(axis=axes, keepdims=True)
    shp = (1, -1) + (1,) * (x.ndim - 2)
    return ((x - mu) / np.sqrt(var + epsilon) * scale.reshape(shp) + bias.reshape(shp)).astype(x.dtype)


def sigmoid(x):
    return (1.0 / (1.0 + np.exp(-x.astype(np.float64)))).astype(x.dtype)


try:  # scipy's erf is vectorised; math.erf is the fallback (same values to double precision)
    from scipy.special import erf as _erf
except ImportError:
    _erf = np.vectorize(math.erf, otypes=[np.float64])


def erf(x):
    return _erf(x.astype(np.float64)).astype(x.dtype)


# ---------------------------------------------------------------- indexing
def slice_(x, starts, ends, axes=None, steps=None):
    axes = list(range(len(starts))) if axes is None else [_axis(int(a), x.ndim) for a in axes]
    steps = [1] * len(starts) if steps is None else steps
    idx = [slice(None)] * x.ndim
    for s, e, a, st in zip(starts, ends, axes, steps):
        idx[a] = slice(int(s), int(e), int(st))  # python slicing clamps like the spec
    return x[tuple(idx)]


def reshape(x, shape, allowzero=0):
    shape = [int(s) for s in shape]
    if not allowzero:
        shape = [x.shape[i] if s == 0 else s for i, s in enumerate(shape)]
    return x.reshape(shape)


def unsqueeze(x, axes):
    r = x.ndim + len(axes)
    y = x
    for a in sorted(_axis(int(a), r) for a in axes):
        y = np.expand_dims(y, a)
    return y


def squeeze(x, axes=None):
    if axes is None:
        return np.squeeze(x)
    return np.squeeze(x, axis=tuple(_axis(int(a), x.ndim) for a in axes))


def gather(x, idx, axis=0):
    axis = _axis(axis, x.ndim)
    idx = np.where(idx < 0, idx + x.shape[axis], idx)
    return np.take(x, idx, axis=axis)


def gather_elements(x, idx, axis=0):
    axis = _axis(axis, x.ndim)
    idx = np.where(idx < 0, idx + x.shape[axis], idx)
    return np.take_along_axis(x, idx, axis=axis)


def gather_nd(x, idx, batch_dims=0):
    assert batch_dims == 0
    k = idx.shape[-1]
    return x[tuple(np.moveaxis(idx, -1, 0)[i] for i in range(k))]


def topk(x, k, axis=-1, largest=1):
    """TopK: ties are broken by the lower index first (stable sort), as the spec says."""
    axis = _axis(axis, x.ndim)
    key = -x if largest else x
    order = np.argsort(key, axis=axis, kind='stable')
    order = np.take(order, np.arange(int(k)), axis=axis)
    return np.take_along_axis(x, order, axis=axis), order.astype(np.int64)


def _reduce(fn, x, axes, keepdims, noop_with_empty_axes=0):
    if axes is None or len(axes) == 0:
        if noop_with_empty_axes:
            return x
        axes = tuple(range(x.ndim))
    return fn(x, axis=tuple(_axis(int(a), x.ndim) for a in axes), keepdims=bool(keepdims))


# ---------------------------------------------------------------- the interpreter
def _opt(ins, i):
    return ins[i] if len(ins) > i and ins[i] is not None else None


def run_node(op, ins, at, nout=1):
    """Evaluates one node: ins = input arrays (None for empty names), at = attributes,
    nout = number of outputs (Split)."""
    if op == 'Conv':
        k = ins[1].shape[2:]
        return [conv(ins[0], ins[1], _opt(ins, 2), at.get('pads', (0,) * 4), at.get('strides', (1, 1)),
                     at.get('dilations', (1, 1)), at.get('group', 1))]
    if op in ('MaxPool', 'AveragePool'):
        assert at.get('ceil_mode', 0) == 0 and at.get('auto_pad', 'NOTSET') == 'NOTSET'
        k, s, p = at['kernel_shape'], at.get('strides', (1, 1)), at.get('pads', (0, 0, 0, 0))
        if op == 'MaxPool':
            assert list(at.get('dilations', (1, 1))) == [1, 1]
            return [max_pool(ins[0], k, s, p)]
        return [average_pool(ins[0], k, s, p, at.get('count_include_pad', 0))]
    if op == 'Resize':
        assert at.get('mode') == 'linear' and at.get('antialias', 0) == 0
        sizes = _opt(ins, 3)
        if sizes is None:
            sizes = np.floor(np.array(ins[0].shape) * ins[2]).astype(np.int64)
        return [resize_linear(ins[0], sizes, at.get('coordinate_transformation_mode', 'half_pixel'))]
    if op == 'GridSample':
        return [grid_sample(ins[0], ins[1], at.get('mode', 'linear'), at.get('padding_mode', 'zeros'),
                            at.get('align_corners', 0))]
    if op == 'InstanceNormalization':
        return [instance_norm(ins[0], ins[1], ins[2], at.get('epsilon', 1e-5))]
    if op == 'LayerNormalization':
        return [layer_norm(ins[0], ins[1], _opt(ins, 2), at.get('axis', -1), at.get('epsilon', 1e-5))]
    if op == 'Softmax':
        return [softmax(ins[0], at.get('axis', -1))]
    if op == 'LogSoftmax':
        return [log_softmax(ins[0], at.get('axis', -1))]
    unary = {'Relu': lambda a: np.maximum(a, 0).astype(a.dtype), 'Sigmoid': sigmoid, 'Erf': erf,
             'Neg': np.negative, 'Exp': np.exp, 'Log': np.log, 'Sin': np.sin, 'Cos': np.cos,
             'Not': np.logical_not, 'Sqrt': np.sqrt}
    if op in unary:
        return [unary[op](ins[0])]
    binary = {'Add': np.add, 'Sub': np.subtract, 'Mul': np.multiply, 'Equal': np.equal,
              'Greater': np.greater, 'Less': np.less, 'And': np.logical_and, 'Or': np.logical_or,
              'MatMul': np.matmul, 'Pow': np.power}
    if op in binary:
        r = binary[op](ins[0], ins[1])
        return [r.astype(ins[0].dtype) if op in ('Add', 'Sub', 'Mul', 'MatMul', 'Pow') else r]
    if op == 'Div':
        if np.issubdtype(ins[0].dtype, np.integer):
            return [np.trunc(ins[0] / ins[1]).astype(ins[0].dtype)]
        return [(ins[0] / ins[1]).astype(ins[0].dtype)]
    if op == 'Transpose':
        return [np.transpose(ins[0], at.get('perm'))]
    if op == 'Reshape':
        return [reshape(ins[0], ins[1], at.get('allowzero', 0))]
    if op == 'Slice':
        return [slice_(ins[0], ins[1], ins[2], _opt(ins, 3), _opt(ins, 4))]
    if op == 'Squeeze':
        return [squeeze(ins[0], _opt(ins, 1))]
    if op == 'Unsqueeze':
        return [unsqueeze(ins[0], ins[1])]
    if op == 'Concat':
        return [np.concatenate(ins, axis=at['axis'])]
    if op == 'Shape':
        shp = np.array(ins[0].shape, dtype=np.int64)
        return [shp[at.get('start', 0):at.get('end', None)]]
    if op == 'Gather':
        return [gather(ins[0], ins[1], at.get('axis', 0))]
    if op == 'GatherElements':
        return [gather_elements(ins[0], ins[1], at.get('axis', 0))]
    if op == 'GatherND':
        return [gather_nd(ins[0], ins[1], at.get('batch_dims', 0))]
    if op == 'NonZero':
        return [np.array(np.nonzero(ins[0]), dtype=np.int64).reshape(ins[0].ndim, -1)]
    if op == 'Where':
        return [np.where(ins[0], ins[1], ins[2])]
    if op == 'Cast':
        return [ins[0].astype(_ONNX_TO_NP[at['to']])]
    if op == 'Clip':
        y = ins[0]
        lo, hi = _opt(ins, 1), _opt(ins, 2)
        if lo is not None:
            y = np.maximum(y, lo)
        if hi is not None:
            y = np.minimum(y, hi)
        return [y.astype(ins[0].dtype)]
    if op == 'Expand':
        shape = np.broadcast_shapes(ins[0].shape, tuple(int(s) for s in ins[1]))
        return [np.broadcast_to(ins[0], shape).copy()]
    if op == 'TopK':
        return list(topk(ins[0], int(np.asarray(ins[1]).reshape(-1)[0]), at.get('axis', -1),
                         at.get('largest', 1)))
    if op == 'Pad':
        assert at.get('mode', 'constant') == 'constant' and _opt(ins, 3) is None
        p = [int(v) for v in ins[1]]
        r = ins[0].ndim
        cval = _opt(ins, 2)
        return [np.pad(ins[0], [(p[i], p[i + r]) for i in range(r)],
                       constant_values=0 if cval is None else cval.reshape(-1)[0])]
    if op == 'ConstantOfShape':
        v = at.get('value', np.zeros(1, np.float32))
        return [np.full([int(d) for d in ins[0]], v.reshape(-1)[0], dtype=v.dtype)]
    if op == 'Identity':
        return [ins[0]]
    if op == 'Split':
        axis = _axis(at.get('axis', 0), ins[0].ndim)
        sizes = _opt(ins, 1)
        if sizes is None:
            sizes = at.get('split')
        if sizes is None:  # equal parts, the last one smaller (opset 18 rule)
            step = -(-ins[0].shape[axis] // nout)
            sizes = [min(step, ins[0].shape[axis] - i * step) for i in range(nout)]
        cuts = np.cumsum([int(v) for v in sizes])[:-1]
        return np.split(ins[0], cuts, axis=axis)
    if op == 'ScatterND':
        assert at.get('reduction', 'none') == 'none'
        out = ins[0].copy()
        idx, upd = ins[1], ins[2]
        k = idx.shape[-1]
        flat_idx = idx.reshape(-1, k)
        flat_upd = upd.reshape((-1,) + out.shape[k:])
        out[tuple(flat_idx.T)] = flat_upd  # indices are unique per the spec
        return [out]
    if op in ('ArgMax', 'ArgMin'):
        axis = _axis(at.get('axis', 0), ins[0].ndim)
        x = ins[0] if op == 'ArgMax' else -ins[0]
        if at.get('select_last_index', 0):
            r = x.shape[axis] - 1 - np.argmax(np.flip(x, axis=axis), axis=axis)
        else:
            r = np.argmax(x, axis=axis)  # first occurrence, as the spec's default
        r = r.astype(np.int64)
        return [np.expand_dims(r, axis) if at.get('keepdims', 1) else r]
    if op == 'Range':
        return [np.arange(ins[0], ins[1], ins[2]).astype(np.asarray(ins[0]).dtype)]
    if op in ('ReduceMean', 'ReduceSum', 'ReduceL2', 'ReduceMax'):
        fns = {'ReduceMean': np.mean, 'ReduceSum': np.sum, 'ReduceMax': np.max,
               'ReduceL2': lambda a, axis, keepdims: np.sqrt(np.sum(a * a, axis=axis, keepdims=keepdims))}
        axes = _opt(ins, 1)
        if axes is None:
            axes = at.get('axes')
        return [np.asarray(_reduce(fns[op], ins[0], axes, at.get('keepdims', 1),
                                   at.get('noop_with_empty_axes', 0))).astype(ins[0].dtype)]
    raise NotImplementedError('onnx_numpy: operator %s is not implemented' % op)


def load(model_or_path):
    return onnx.load(model_or_path) if isinstance(model_or_path, str) else model_or_path


def initializers(model):
    return {i.name: numpy_helper.to_array(i) for i in model.graph.initializer}


def run_model(model_or_path, feeds, want=None):
    """Runs the graph on feeds (name -> array); returns {name: array} for want (default: outputs)."""
    model = load(model_or_path)
    g = model.graph
    env = initializers(model)
    for n in g.node:
        if n.op_type == 'Constant':
            env[n.output[0]] = _attrs(n)['value']
    env.update({k: np.asarray(v) for k, v in feeds.items()})
    want = [o.name for o in g.output] if want is None else list(want)
    for n in g.node:
        if n.op_type == 'Constant':
            continue
        ins = [env[i] if i else None for i in n.input]
        outs = run_node(n.op_type, ins, _attrs(n), len(n.output))
        for name, v in zip(n.output, outs):
            if name:
                env[name] = np.asarray(v)
    missing = [w for w in want if w not in env]
    if missing:
        raise KeyError('onnx_numpy: no tensor named %s in the graph' % missing)
    return {w: env[w] for w in want}
