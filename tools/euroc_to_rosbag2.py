#!/usr/bin/python3
"""Writes an EuRoC ASL folder (mav0/cam0, cam1, imu0) as a rosbag2 bag with sqlite3 storage and
CDR-serialized messages (sensor_msgs/msg/Image, CompressedImage, Imu) under EuRoC's topic names,
with Python's own sqlite3 module (no ROS installation needed). Used by the rosbag2 tests.

  /usr/bin/python3 tools/euroc_to_rosbag2.py SEQ OUT_DIR [--encoding mono8|rgb8|png] [--big-endian]

OUT_DIR gets OUT_DIR_0.db3 (the tables of rosbag2's sqlite3 storage plugin: schema, metadata,
topics, messages) and metadata.yaml. Message timestamps and header stamps are the csv timestamps.
The CDR is written here from the OMG XCDR1 rules (4-byte encapsulation header, each primitive
aligned to its size relative to the end of the header), independently of the C++ decoder.
"""
import argparse
import csv
import heapq
import os
import sqlite3
import struct
import sys



def pil_image():
    """PIL's Image module, needed for raw images only (png is copied as it is)."""
    try:
        from PIL import Image
        return Image
    except ImportError as e:  # the tests skip on this exit status
        print("euroc_to_rosbag2: python3-pil missing: %s" % e, file=sys.stderr)
        sys.exit(77)


class Cdr:
    def __init__(self, big_endian=False):
        self.e = '>' if big_endian else '<'
        self.body = bytearray()
        self.head = b'\x00\x00\x00\x00' if big_endian else b'\x00\x01\x00\x00'

    def _align(self, n):
        while len(self.body) % n:
            self.body.append(0)

    def prim(self, fmt, v):
        n = struct.calcsize(fmt)
        self._align(n)
        self.body += struct.pack(self.e + fmt, v)

    def string(self, s):
        b = s.encode() + b'\x00'
        self.prim('I', len(b))
        self.body += b

    def octets(self, b):
        self.prim('I', len(b))
        self.body += b

    def header(self, ns, frame_id):
        self.prim('i', ns // 1000000000)
        self.prim('I', ns % 1000000000)
        self.string(frame_id)

    def bytes(self):
        return self.head + bytes(self.body)


def rows(path):
    with open(path) as f:
        for r in csv.reader(f):
            if r and not r[0].startswith('#'):
                yield [c.strip() for c in r]


def image_msg(ns, path, cam, encoding, be):
    m = Cdr(be)
    m.header(ns, cam)
    if encoding == 'png':
        m.string('png')
        with open(path, 'rb') as f:
            m.octets(f.read())
        return m.bytes()
    img = pil_image().open(path).convert('L' if encoding == 'mono8' else 'RGB')
    w, h = img.size
    ch = 1 if encoding == 'mono8' else 3
    m.prim('I', h)
    m.prim('I', w)
    m.string(encoding)
    m.prim('B', 1 if be else 0)
    m.prim('I', w * ch)
    m.octets(img.tobytes())
    return m.bytes()


def imu_msg(ns, w, a, be):
    m = Cdr(be)
    m.header(ns, 'imu0')
    for v in (0.0, 0.0, 0.0, 1.0):
        m.prim('d', v)
    for block in (w, a):
        for _ in range(9):
            m.prim('d', 0.0)
        for v in block:
            m.prim('d', v)
    for _ in range(9):
        m.prim('d', 0.0)
    return m.bytes()


def messages(seq, encoding, be):
    mav0 = os.path.join(seq, 'mav0')
    streams = []
    def camera(cam):
        d = os.path.join(mav0, cam)
        return ((int(r[0]), '/%s/image_raw' % cam, os.path.join(d, 'data', r[1]), cam)
                for r in rows(os.path.join(d, 'data.csv')))
    for cam in ('cam0', 'cam1'):
        if os.path.isdir(os.path.join(mav0, cam)):
            streams.append(camera(cam))
    streams.append(((int(r[0]), '/imu0', [float(x) for x in r[1:7]], None)
                    for r in rows(os.path.join(mav0, 'imu0', 'data.csv'))))
    for ns, topic, payload, cam in heapq.merge(*streams, key=lambda m: m[0]):
        if cam:
            yield ns, topic, image_msg(ns, payload, cam, encoding, be)
        else:
            yield ns, topic, imu_msg(ns, payload[0:3], payload[3:6], be)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('seq')
    ap.add_argument('out')
    ap.add_argument('--encoding', default='mono8', choices=['mono8', 'rgb8', 'png'])
    ap.add_argument('--big-endian', action='store_true')
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    name = os.path.basename(os.path.normpath(a.out)) + '_0.db3'
    db = sqlite3.connect(os.path.join(a.out, name))
    db.executescript("""
        CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
        CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
        CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                            serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
        CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL,
                              data BLOB NOT NULL);
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
        INSERT INTO schema VALUES (3, 'humble');
    """)
    image_type = 'sensor_msgs/msg/CompressedImage' if a.encoding == 'png' else 'sensor_msgs/msg/Image'
    topics = {'/cam0/image_raw': image_type, '/cam1/image_raw': image_type, '/imu0': 'sensor_msgs/msg/Imu'}
    ids = {}
    for i, (t, ty) in enumerate(topics.items(), start=1):
        db.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '')", (i, t, ty))
        ids[t] = i
    counts = {t: 0 for t in topics}
    first = last = None
    for ns, topic, data in messages(a.seq, a.encoding, a.big_endian):
        db.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", (ids[topic], ns, data))
        counts[topic] += 1
        first = ns if first is None else first
        last = ns
    db.commit()
    db.close()
    with open(os.path.join(a.out, 'metadata.yaml'), 'w') as f:
        f.write("rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
                "  duration:\n    nanoseconds: %d\n  starting_time:\n    nanoseconds_since_epoch: %d\n"
                "  message_count: %d\n  topics_with_message_count:\n" % (last - first, first, sum(counts.values())))
        for t, n in counts.items():
            f.write("    - topic_metadata:\n        name: %s\n        type: %s\n        serialization_format: cdr\n"
                    "        offered_qos_profiles: ''\n      message_count: %d\n" % (t, topics[t], n))
        f.write("  compression_format: ''\n  compression_mode: ''\n  relative_file_paths:\n    - %s\n" % name)


if __name__ == '__main__':
    main()
