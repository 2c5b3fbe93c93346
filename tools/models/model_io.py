"""Shared helpers of the model tools: locating ../shared, loading EuRoC images and calibration,
and the simple binary tensor format read by the C++ parity tests.

Binary tensor file (little endian), written by write_tensors / read by read_tensors:
    int64 count
    count times: int64 ndims, int64 dims[ndims], float32 data[prod(dims)] (row major)
Integer tensors are stored as float32 too (exact below 2^24), so a reader needs one code path.
"""
import os
import struct

import numpy as np


def source_dir():
    """The repository root: $DKVINS_SOURCE_DIR, else two levels above this file."""
    env = os.environ.get('DKVINS_SOURCE_DIR')
    if env:
        return env
    return os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))


def shared_dir():
    """../shared beside the repository (read-only data and weights)."""
    return os.path.abspath(os.path.join(source_dir(), '..', 'shared'))


def shared_path(*parts):
    return os.path.join(shared_dir(), *parts)


def load_gray(path):
    """A PNG as float32 [H, W] in [0, 1] (8-bit gray or colour, converted by luminance)."""
    from PIL import Image
    img = Image.open(path)
    if img.mode not in ('L', 'I;16'):
        img = img.convert('L')
    a = np.asarray(img)
    scale = 65535.0 if a.dtype == np.uint16 else 255.0
    return (a.astype(np.float32) / scale)


def euroc_pair(index=0, dataset='data/euroc_v101_micro'):
    """(left, right) gray images [480, 752] of the index-th stereo pair, and their file name."""
    root = shared_path(dataset, 'mav0')
    names = sorted(os.listdir(os.path.join(root, 'cam0', 'data')))
    name = names[index]
    return (load_gray(os.path.join(root, 'cam0', 'data', name)),
            load_gray(os.path.join(root, 'cam1', 'data', name)), name)


def _yaml_list(text, key):
    i = text.index(key + ':')
    j = text.index('[', i)
    k = text.index(']', j)
    return [float(v) for v in text[j + 1:k].replace('\n', ' ').split(',')]


def euroc_camera(cam, dataset='data/euroc_v101_micro'):
    """{'K': 3x3, 'dist': [k1, k2, p1, p2], 'T_BS': 4x4} from the EuRoC sensor.yaml of cam0/cam1."""
    with open(shared_path(dataset, 'mav0', cam, 'sensor.yaml')) as f:
        text = f.read()
    fu, fv, cu, cv = _yaml_list(text, 'intrinsics')
    return {'K': np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1.0]]),
            'dist': np.array(_yaml_list(text, 'distortion_coefficients')),
            'T_BS': np.array(_yaml_list(text, 'data')).reshape(4, 4)}


def undistort_points(uv, cam, iters=20):
    """Pixels -> normalized image coordinates (radial-tangential model inverted by fixed point)."""
    K, (k1, k2, p1, p2) = cam['K'], cam['dist']
    xd = (uv[:, 0] - K[0, 2]) / K[0, 0]
    yd = (uv[:, 1] - K[1, 2]) / K[1, 1]
    x, y = xd.copy(), yd.copy()
    for _ in range(iters):
        r2 = x * x + y * y
        rad = 1 + k1 * r2 + k2 * r2 * r2
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        x, y = (xd - dx) / rad, (yd - dy) / rad
    return np.stack([x, y], axis=1)


def stereo_epipolar_error(uv0, uv1, dataset='data/euroc_v101_micro'):
    """Distance of each uv1 (undistorted, in cam1 pixels of fx) to the epipolar line of uv0."""
    c0, c1 = euroc_camera('cam0', dataset), euroc_camera('cam1', dataset)
    T = np.linalg.inv(c1['T_BS']) @ c0['T_BS']  # cam0 -> cam1
    R, t = T[:3, :3], T[:3, 3]
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    E = tx @ R
    x0 = np.c_[undistort_points(uv0, c0), np.ones(len(uv0))]
    x1 = np.c_[undistort_points(uv1, c1), np.ones(len(uv1))]
    l1 = x0 @ E.T
    d = np.abs(np.sum(l1 * x1, axis=1)) / np.linalg.norm(l1[:, :2], axis=1)
    return d * c1['K'][0, 0]


def write_tensors(path, tensors):
    """Writes a list of arrays in the format described at the top of this file."""
    with open(path, 'wb') as f:
        f.write(struct.pack('<q', len(tensors)))
        for t in tensors:
            a = np.array(t, dtype='<f4', order='C')  # keeps 0-d tensors 0-d
            f.write(struct.pack('<q', a.ndim))
            f.write(struct.pack('<%dq' % a.ndim, *a.shape))
            f.write(a.tobytes())


def read_tensors(path):
    with open(path, 'rb') as f:
        data = f.read()
    (count,), off, out = struct.unpack_from('<q', data, 0), 8, []
    for _ in range(count):
        (nd,) = struct.unpack_from('<q', data, off)
        off += 8
        dims = struct.unpack_from('<%dq' % nd, data, off)
        off += 8 * nd
        n = int(np.prod(dims)) if nd else 1
        out.append(np.frombuffer(data, '<f4', n, off).reshape(dims).copy())
        off += 4 * n
    return out
