#!/usr/bin/python3
"""Writes an EuRoC ASL folder (mav0/cam0, cam1, imu0) as a ROS 1 bag with EuRoC's topic names,
using Debian's python3-rosbag (no ROS installation needed). Used by the bag tests and the bag
benchmark; handy to make a bag from any EuRoC-format folder.

  /usr/bin/python3 tools/euroc_to_rosbag.py SEQ OUT.bag [--compression none|bz2|lz4]
      [--encoding mono8|bgr8|rgb8|png] [--repeat N] [--max-frames N] [--chunk-kib 768] [--cam1-frames N]
      [--zero-header-stamps]

Message stamps and record times are the csv timestamps; --encoding png writes
sensor_msgs/CompressedImage; --repeat N plays the sequence N times, shifted in time (a large bag
for the memory benchmark).
"""
import argparse
import csv
import heapq
import os
import sys

import numpy as np
from PIL import Image as PilImage

try:
    import genpy
    import rosbag
    from sensor_msgs.msg import CompressedImage, Image, Imu
except ImportError as e:  # the tests skip on this exit status
    print("euroc_to_rosbag: python3-rosbag / python3-sensor-msgs missing (apt-get install python3-rosbag "
          "python3-roslz4 python3-sensor-msgs): %s" % e, file=sys.stderr)
    sys.exit(77)


def rows(path):
    with open(path) as f:
        for r in csv.reader(f):
            if r and not r[0].startswith('#'):
                yield [c.strip() for c in r]


def stamp(ns):
    return genpy.Time(ns // 1000000000, ns % 1000000000)


def image_msg(path, t_ns, encoding, frame):
    grey = np.asarray(PilImage.open(path).convert('L'))
    if encoding == 'png':
        m = CompressedImage()
        m.format = 'png'
        with open(path, 'rb') as f:
            m.data = f.read()
    else:
        m = Image()
        m.height, m.width = grey.shape
        m.encoding = encoding
        if encoding == 'mono8':
            px = grey
        else:  # grey replicated: converting back to grey gives the same pixels
            px = np.repeat(grey[:, :, None], 3, axis=2)
        m.step = px.shape[1] * (1 if px.ndim == 2 else 3)
        m.data = np.ascontiguousarray(px).tobytes()
    m.header.stamp = stamp(t_ns)
    m.header.frame_id = frame
    return m


def imu_msg(r):
    m = Imu()
    t = int(r[0])
    m.header.stamp = stamp(t)
    m.header.frame_id = 'imu4'
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = (float(v) for v in r[1:4])
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = (float(v) for v in r[4:7])
    return m


def events(mav0, max_frames, offset, cam1_frames=0):
    """(t, order, topic, make) for every message, one stream per sensor."""
    streams = []
    for i, cam in enumerate(('cam0', 'cam1')):
        csv_path = os.path.join(mav0, cam, 'data.csv')
        if not os.path.exists(csv_path):
            continue
        rs = list(rows(csv_path))[:max_frames] if max_frames else list(rows(csv_path))
        if i == 1 and cam1_frames:
            rs = rs[:cam1_frames]
        missing = [r for r in rs if not os.path.exists(os.path.join(mav0, cam, 'data', r[1]))]
        for r in missing:  # as dkvins's EuRoC reader: the row is skipped
            print('euroc_to_rosbag: %s/data/%s is missing; row skipped' % (cam, r[1]), file=sys.stderr)
        rs = [r for r in rs if r not in missing]
        streams.append([(int(r[0]) + offset, i, '/%s/image_raw' % cam, os.path.join(mav0, cam, 'data', r[1]))
                        for r in rs])
    imu_csv = os.path.join(mav0, 'imu0', 'data.csv')
    if os.path.exists(imu_csv):
        last = streams[0][-1][0] + 100000000 if streams else None
        streams.append([(int(r[0]) + offset, 2, '/imu0', r) for r in rows(imu_csv)
                        if last is None or int(r[0]) + offset <= last])
    return heapq.merge(*streams)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('seq')
    ap.add_argument('out')
    ap.add_argument('--compression', default='none', choices=['none', 'bz2', 'lz4'])
    ap.add_argument('--encoding', default='mono8', choices=['mono8', 'bgr8', 'rgb8', 'png'])
    ap.add_argument('--repeat', type=int, default=1)
    ap.add_argument('--max-frames', type=int, default=0)
    ap.add_argument('--chunk-kib', type=int, default=768)
    ap.add_argument('--cam1-frames', type=int, default=0, help='cam1 stops after N images (a failing camera)')
    ap.add_argument('--zero-header-stamps', action='store_true',
                    help='header stamps 0 (drivers that leave them unset); record times stay the csv stamps')
    a = ap.parse_args()
    mav0 = os.path.join(a.seq, 'mav0') if os.path.isdir(os.path.join(a.seq, 'mav0')) else a.seq
    first = int(next(rows(os.path.join(mav0, 'cam0', 'data.csv')))[0])
    last = int(list(rows(os.path.join(mav0, 'cam0', 'data.csv')))[-1][0])
    period = last - first + 1000000000  # 1 s gap between repeats
    bag = rosbag.Bag(a.out, 'w', compression=a.compression, chunk_threshold=a.chunk_kib * 1024)
    n = 0
    try:
        for k in range(a.repeat):
            for t, kind, topic, src in events(mav0, a.max_frames, k * period, a.cam1_frames):
                msg = imu_msg([str(t)] + src[1:]) if kind == 2 else image_msg(src, t, a.encoding, 'cam%d' % kind)
                if a.zero_header_stamps:
                    msg.header.stamp = genpy.Time(0, 0)
                bag.write(topic, msg, t=stamp(t))
                n += 1
    finally:
        bag.close()
    print('euroc_to_rosbag: %d messages -> %s (%s, %s)' % (n, a.out, a.compression, a.encoding))


if __name__ == '__main__':
    main()
