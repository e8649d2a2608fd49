"""ROS bags: ``export-bag`` read back through the rosbags reader, ``import-bag`` of exported bags, of a
ROS 1 and a ROS 2 recording written here with rosbags' writers, their errors, and ``bag-info``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from realdata import rosbag  # noqa: E402
from realdata.importer import import_carmen  # noqa: E402
from realdata.rosbag import bag_info, bag_times, export_bag, format_bag_info, import_bag  # noqa: E402
from simulator.factory import generate  # noqa: E402
from slamfd.cli import main as cli_main  # noqa: E402
from slamfd.core.dataset import open_dataset  # noqa: E402
from slamfd.core.errors import SlamfdWarning  # noqa: E402

from .test_carmen import room_log  # noqa: E402

SPEC = {
    "name": "bag-test",
    "sequences": [
        {"scene": "vegetation", "frames": 4, "seed": 1, "split": "train"},  # multi-echo returns
        {"scene": "tunnel", "frames": 3, "seed": 2, "split": "test"},
    ],
}
NAMES = ("front", "front_left", "rear_left", "rear_right", "front_right")
FRAME_COLS = (
    "t",
    "sequence",
    "index",
    "pose",
    "odom",
    "label",
    "crb_sigma_xy",
    "crb_sigma_yaw",
    "ambiguity",
    "match_error",
    "family",
    "semantic",
    "beam_offset",
)
BEAM_COLS = ("range", "angle", "sensor", "echo", "stamp")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("bag") / "small.h5"
    # the geometry signals: a bag carries the frames, the returns and the label signals of FRAME_COLS, never
    # the backends' aberrance
    generate(SPEC, out, progress=False, signals="geometry")
    return out


@pytest.fixture(scope="module", params=rosbag.STORAGES)
def exported(request, dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"bag-{request.param}") / "bag"
    res = export_bag(dataset, out, storage=request.param)
    return out, res


def _messages(bag, topic):
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [(t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages(connections=conns)]


def _same_frames(a_path, b_path, beams=BEAM_COLS, echo0=False):
    with open_dataset(a_path) as a, open_dataset(b_path) as b:
        assert len(a) == len(b)
        for c in FRAME_COLS if not echo0 else [c for c in FRAME_COLS if c != "beam_offset"]:
            x, y = a.frames[c], b.frames[c]
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), c
        for k in range(len(a)):
            fa, fb = a.frame(k), b.frame(k)
            keep = fa["echo"] == 0 if echo0 else slice(None)
            for c in beams:
                assert np.array_equal(fa[c][keep], fb[c]), (k, c)
            # xy is recomputed from the float32 range, the angle and the mount: float32 rounding only
            np.testing.assert_allclose(fb["xy"], fa["xy"][keep], atol=2e-5)
            assert np.all(fb["object"] == -1) and np.all(np.isnan(fb["normal"]))


# ------------------------------------------------------------------------------------------ export


@pytest.mark.slow
def test_rosbags_reader_gives_back_ranges_angles_stamps_poses_labels(dataset, exported):
    bag, res = exported
    with open_dataset(dataset) as ds:
        F, fr = len(ds), {c: ds.frames[c] for c in FRAME_COLS}
        mounts = ds.sensors["mount_poses"]
        beams = [ds.frame(k) for k in range(F)]
    bag_t = bag_times(fr["t"], fr["sequence"])
    assert res["frames"] == F and res["topics"] == [f"/scan/{n}" for n in NAMES]
    # /tf_static: the rig's mounts, base_link -> laser_<name>
    ((_, static),) = _messages(bag, "/tf_static")
    assert [tf.child_frame_id for tf in static.transforms] == [f"laser_{n}" for n in NAMES]
    for tf, m in zip(static.transforms, mounts, strict=True):
        q = tf.transform.rotation
        assert tf.header.frame_id == "base_link"
        assert (tf.transform.translation.x, tf.transform.translation.y) == (m[0], m[1])
        assert math.isclose(2 * math.atan2(q.z, q.w), m[2], abs_tol=1e-15)
    record = json.loads(_messages(bag, "/slamfd/dataset")[0][1].data)
    tables = [rosbag.BeamTable.from_dict(s["table"]) for s in record["scans"]]
    # scans: the nearest echo of every beam at its slot, +inf elsewhere; angles and times from the grid
    for i, name in enumerate(NAMES):
        scans = _messages(bag, f"/scan/{name}")
        echoes = _messages(bag, f"/echoes/{name}")
        assert len(scans) == len(echoes) == F
        for k, ((_, msg), (_, multi)) in enumerate(zip(scans, echoes, strict=True)):
            b = beams[k]
            m = b["sensor"] == i
            first = m & (b["echo"] == 0)
            ranges = np.asarray(msg.ranges)
            slot = np.rint((b["angle"][first] - msg.angle_min) / msg.angle_increment).astype(int)
            assert msg.header.frame_id == f"laser_{name}" and msg.angle_increment > 0
            assert np.array_equal(ranges[slot], b["range"][first])
            assert np.isfinite(ranges).sum() == first.sum() and np.all(np.isposinf(np.delete(ranges, slot)))
            # the grid's angles agree with the returns' own within float32 rounding of angle_increment
            grid = msg.angle_min + slot * msg.angle_increment
            np.testing.assert_allclose(grid, b["angle"][first], atol=2e-6)
            # beam times on the bag clock (each sequence shifted to follow the previous one)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            beam_t = bag_t[k] - fr["t"][k] + b["stamp"][first]
            np.testing.assert_allclose(stamp + slot * msg.time_increment, beam_t, atol=2e-6)
            assert msg.time_increment < 0  # the Lux sweeps clockwise: the rightmost beam is the last
            # every echo, nearest first, on the MultiEchoLaserScan
            got = np.concatenate([np.asarray(e.echoes) for e in multi.ranges])
            assert np.array_equal(np.sort(got), np.sort(b["range"][m]))
            # the exact beam table gives the returns' angles and stamps bit for bit
            sl = rosbag._slots_of(tables[i], b["angle"][m])
            assert np.array_equal(tables[i].slot_angle[sl], b["angle"][m])
            assert np.array_equal(fr["t"][k] + tables[i].slot_offset[sl], b["stamp"][m])
    assert any(int(e.max()) > 0 for e in (b["echo"] for b in beams))
    # poses, odometry, labels
    gt, odom = _messages(bag, "/ground_truth"), _messages(bag, "/odom")
    labels, rows = _messages(bag, "/slamfd/label"), _messages(bag, "/slamfd/frame")
    for k in range(F):
        for (_, msg), ref, parent in ((gt[k], fr["pose"][k], "map"), (odom[k], fr["odom"][k], "odom")):
            p = msg.pose.pose
            assert (msg.header.frame_id, msg.child_frame_id) == (parent, "base_link")
            assert (p.position.x, p.position.y) == (ref[0], ref[1])
            assert math.isclose(2 * math.atan2(p.orientation.z, p.orientation.w), ref[2], abs_tol=1e-15)
        row = json.loads(rows[k][1].data)
        assert row["t"] == fr["t"][k] and row["pose"] == fr["pose"][k].tolist()
        assert row["odom"] == fr["odom"][k].tolist() and row["family"] == str(fr["family"][k])
        values = np.asarray(labels[k][1].data)
        want = [
            fr["label"][k],
            fr["semantic"][k],
            fr["crb_sigma_xy"][k],
            fr["crb_sigma_yaw"][k],
            fr["ambiguity"][k],
            *fr["match_error"][k],
        ]
        assert np.array_equal(values, np.array(want, np.float64), equal_nan=True)
        assert labels[k][1].layout.dim[0].label == ",".join(rosbag.LABEL_FIELDS)
    # the bag clock runs once: the second sequence follows the first, one period later
    times = [t for t, _ in gt]
    assert np.all(np.diff(times) > 0)
    assert times == [rosbag.to_ns(x) for x in bag_times(fr["t"], fr["sequence"])]


def test_mcap_bag_reads_in_the_official_mcap_library(dataset, tmp_path):
    # an independent reader: the MCAP project's own library and its ROS 2 decoder (what rosbag2's mcap
    # storage writes and reads), not rosbags
    pytest.importorskip("mcap_ros2")
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = tmp_path / "b"
    export_bag(dataset, bag, storage="mcap")
    (path,) = bag.glob("*.mcap")
    with open_dataset(dataset) as ds:
        beams = [ds.frame(k) for k in range(len(ds))]
        pose = ds.frames["pose"]
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        kinds = {
            c.topic: (
                summary.schemas[c.schema_id].name,
                summary.schemas[c.schema_id].encoding,
                c.message_encoding,
            )
            for c in summary.channels.values()
        }
        assert kinds["/scan/front"] == ("sensor_msgs/msg/LaserScan", "ros2msg", "cdr")
        assert kinds["/echoes/rear_left"] == ("sensor_msgs/msg/MultiEchoLaserScan", "ros2msg", "cdr")
        assert kinds["/tf_static"] == ("tf2_msgs/msg/TFMessage", "ros2msg", "cdr")
        scans = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/scan/front"])]
        fh.seek(0)
        gt = [
            m
            for _, _, _, m in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/ground_truth"]
            )
        ]
    assert len(scans) == len(gt) == len(beams)
    for msg, b in zip(scans, beams, strict=True):
        first = (b["sensor"] == 0) & (b["echo"] == 0)
        ranges = np.asarray(msg.ranges, dtype=np.float32)
        assert np.array_equal(np.sort(ranges[np.isfinite(ranges)]), np.sort(b["range"][first]))
    assert [(m.pose.pose.position.x, m.pose.pose.position.y) for m in gt] == [tuple(p[:2]) for p in pose]


def test_bag_times_put_sequences_one_after_the_other():
    t = np.array([0.0, 0.1, 0.2, 0.0, 0.1, 0.0])
    seq = np.array([0, 0, 0, 1, 1, 2])
    np.testing.assert_allclose(bag_times(t, seq), [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert np.array_equal(bag_times(t[:3], seq[:3]), t[:3])
    # a log whose time steps back (or repeats) plays in order: held one MIN_STEP after the previous frame
    back = bag_times(np.array([1.0, 2.0, 1.5, 2.0, 3.0]), np.zeros(5, int))
    np.testing.assert_allclose(back, [1.0, 2.0, 2.0 + 1e-6, 2.0 + 2e-6, 3.0])
    assert np.all(np.diff(back) > 0)
    # a bag's clock cannot start before 0: negative times (a log's filled times) move forward together
    np.testing.assert_allclose(bag_times(np.array([-0.5, 0.0, 0.5]), np.zeros(3, int)), [0.0, 0.5, 1.0])
    assert bag_times(np.array([-2.0]), np.zeros(1, int)).tolist() == [0.0]
    assert bag_times(np.zeros(0), np.zeros(0, int)).tolist() == []


def test_bag_info_lists_the_topics_as_ros2_bag_info(dataset, exported):
    bag, res = exported
    info = bag_info(bag)
    with open_dataset(dataset) as ds:
        F = len(ds)
    want = {
        "/tf_static": ("tf2_msgs/msg/TFMessage", 1),
        "/slamfd/dataset": ("std_msgs/msg/String", 1),
        "/tf": ("tf2_msgs/msg/TFMessage", F),
        "/odom": ("nav_msgs/msg/Odometry", F),
        "/ground_truth": ("nav_msgs/msg/Odometry", F),
        "/slamfd/frame": ("std_msgs/msg/String", F),
        "/slamfd/label": ("std_msgs/msg/Float64MultiArray", F),
    }
    want.update({f"/scan/{n}": ("sensor_msgs/msg/LaserScan", F) for n in NAMES})
    want.update({f"/echoes/{n}": ("sensor_msgs/msg/MultiEchoLaserScan", F) for n in NAMES})
    want["/scan"] = ("sensor_msgs/msg/LaserScan", F)
    assert {k: v[:2] for k, v in info["topics"].items()} == want
    assert info["messages"] == res["messages"] == sum(n for _, n in want.values())
    assert info["storage"] == res["storage"] and info["bytes"] <= res["bytes"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == rosbag.BAG_VERSION == 8 and meta["message_count"] == info["messages"]
    assert meta["storage_identifier"] == res["storage"]
    if res["storage"] == "mcap":  # a ROS 2 bag's .mcap file alone reads too
        (alone,) = bag.glob("*.mcap")
        assert bag_info(alone)["storage"] == "mcap" and bag_info(alone)["topics"] == info["topics"]
    text = format_bag_info(info)
    line = "Topic: /scan/front | Type: sensor_msgs/msg/LaserScan | Count: 7 | Serialization Format: cdr"
    assert line in text


def test_merged_scan_is_the_nearest_return_of_every_bearing(dataset, exported):
    bag, res = exported
    assert res["merged"]
    with open_dataset(dataset) as ds:
        beams = [ds.frame(k) for k in range(len(ds))]
    for (_, msg), b in zip(_messages(bag, "/scan"), beams, strict=True):
        assert msg.header.frame_id == "base_link" and msg.angle_min == pytest.approx(-math.pi)
        n = len(msg.ranges)
        assert n == 1440 and msg.angle_increment == pytest.approx(2 * math.pi / n)  # the Lux's 0.25 degree
        first = b["echo"] == 0
        xy = b["xy"][first].astype(np.float64)
        r = np.hypot(xy[:, 0], xy[:, 1]).astype(np.float32)
        bins = np.rint((np.arctan2(xy[:, 1], xy[:, 0]) + math.pi) / (2 * math.pi / n)).astype(int) % n
        nearest = {}
        for i, v in zip(bins.tolist(), r.tolist(), strict=True):
            nearest[i] = min(v, nearest.get(i, np.inf))
        ranges = np.asarray(msg.ranges)
        assert {i: float(v) for i, v in enumerate(ranges) if np.isfinite(v)} == pytest.approx(nearest)


def test_merged_ranges_on_points_at_known_bearings():
    xy = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 1.5], [-3.0, 0.0], [5.0, 0.0]])
    echo = np.array([0, 0, 0, 0, 1])  # the second echo at 0 degrees is not the nearest return
    ranges, amin, inc = rosbag.merged_ranges(xy, echo, math.radians(90))
    assert (amin, inc) == (-math.pi, math.pi / 2)
    # bins centred on -180, -90, 0 and 90 degrees
    assert ranges.tolist() == [3.0, np.inf, 1.0, 1.5]


def test_export_of_one_sequence(dataset, tmp_path):
    res = export_bag(dataset, tmp_path / "seq1", sequence=1)
    assert res["frames"] == 3
    rows = [json.loads(m.data) for _, m in _messages(tmp_path / "seq1", "/slamfd/frame")]
    assert [(r["sequence"], r["index"]) for r in rows] == [(1, 0), (1, 1), (1, 2)]
    with pytest.raises(rosbag.InputError, match="no sequence 5"):
        export_bag(dataset, tmp_path / "seq5", sequence=5)


# ------------------------------------------------------------------------------------------ import


def test_import_of_an_exported_bag_gives_the_same_frames(dataset, exported, tmp_path):
    bag, _ = exported
    out = import_bag(bag, tmp_path / "back.h5", scans=[f"/echoes/{n}" for n in NAMES])
    _same_frames(dataset, out)
    with open_dataset(dataset) as a, open_dataset(out) as b:
        assert a.sequences == b.sequences
        assert b.sensors["names"] == a.sensors["names"]
        np.testing.assert_allclose(b.sensors["mount_poses"], a.sensors["mount_poses"], atol=1e-15)
        assert b.attrs["spec"] == a.attrs["spec"] and b.attrs["label_rule"] == a.attrs["label_rule"]


def test_import_of_the_laserscans_gives_the_nearest_echoes(dataset, exported, tmp_path):
    bag, _ = exported
    out = import_bag(bag, tmp_path / "first.h5", scans=[f"/scan/{n}" for n in NAMES])
    _same_frames(dataset, out, echo0=True)


def test_carmen_dataset_round_trip_with_beam_tables_from_the_returns(tmp_path):
    log, *_ = room_log(tmp_path)
    # the third scan's time steps back before the second's, as some real logs' do
    lines = log.read_text().splitlines()
    (i,) = [j for j, line in enumerate(lines) if line.startswith("FLASER") and line.endswith(" 11.0 h 11.0")]
    lines[i] = lines[i][: -len(" 11.0 h 11.0")] + " 10.25 h 10.25"
    log.write_text("\n".join(lines) + "\n")
    ds_path = import_carmen(log, tmp_path / "room.h5")
    notes = []
    export_bag(ds_path, tmp_path / "room-bag", storage="sqlite3", say=notes.append)
    assert any("1 frames have a time not after the previous frame's" in n for n in notes)
    with open_dataset(ds_path) as ds:
        (name,) = ds.sensors["names"]
        assert ds.frames["t"].tolist() == [10.0, 10.5, 10.25, 20.0]
    out = import_bag(tmp_path / "room-bag", tmp_path / "back.h5", scans=[f"/scan/{rosbag.ros_name(name)}"])
    _same_frames(ds_path, out)


def test_cli_export_import_and_info(dataset, tmp_path, capsys):
    assert cli_main(["export-bag", str(dataset), "--out", str(tmp_path / "b"), "--storage", "sqlite3"]) == 0
    assert "7 frames" in capsys.readouterr().out
    args = ["import-bag", str(tmp_path / "b"), "--out", str(tmp_path / "d.h5")]
    for n in NAMES:
        args += ["--scan", f"/echoes/{n}"]
    assert cli_main(args) == 0
    _same_frames(dataset, tmp_path / "d.h5")
    assert cli_main(["bag-info", str(tmp_path / "b")]) == 0
    assert "Storage id:        sqlite3" in capsys.readouterr().out


# ------------------------------------------------------------------------------------------ user recordings


def _yaw_q(ts, yaw, roll=0.0):
    q = ts.types["geometry_msgs/msg/Quaternion"]
    cr, sr, cy, sy = math.cos(roll / 2), math.sin(roll / 2), math.cos(yaw / 2), math.sin(yaw / 2)
    return q(x=sr * cy, y=-sr * sy if roll else 0.0, z=cr * sy, w=cr * cy)


def write_recording(path, ros1: bool, tf_static: bool = True):
    """A hand-made recording: two lasers (``laser_a`` 1 m ahead turned left, ``laser_b`` 1 m behind, upside
    down) at 10 Hz, 3 scans each, odometry at 20 Hz along x at 1 m/s; returns the expected values."""
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if ros1:  # the noetic store has no tf2_msgs: the message as ROS 1 defines it
        from rosbags.typesys import get_types_from_msg

        tf_msg = get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
        ts.register(tf_msg)
    T = ts.types

    def stamp(t):
        sec, ns = divmod(int(round(t * 1e9)), 1_000_000_000)
        return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=ns)

    def header(t, frame):
        kw = {"seq": 0} if ros1 else {}
        return T["std_msgs/msg/Header"](**kw, stamp=stamp(t), frame_id=frame)

    def ser(msg, typ):
        return ts.serialize_ros1(msg, typ) if ros1 else ts.serialize_cdr(msg, typ)

    v3, tr = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Transform"]
    mounts = {"laser_a": (1.0, 0.0, math.pi / 2, 0.0), "laser_b": (-1.0, 0.0, 0.0, math.pi)}
    statics = [
        T["geometry_msgs/msg/TransformStamped"](
            header=header(0.0, "base_link"),
            child_frame_id=f,
            transform=tr(translation=v3(x=x, y=y, z=0.3), rotation=_yaw_q(ts, yaw, roll)),
        )
        for f, (x, y, yaw, roll) in mounts.items()
    ]
    scans = {"laser_a": [], "laser_b": []}
    for k in range(3):
        t = 100.0 + 0.1 * k
        for f, r in (
            ("laser_a", [1.0, 2.0 + k, np.inf, 0.05]),
            ("laser_b", [3.0, np.nan]),
        ):
            n = len(r)
            scans[f].append(
                T["sensor_msgs/msg/LaserScan"](
                    header=header(t + (0.002 if f == "laser_b" else 0.0), f),
                    angle_min=-0.5,
                    angle_max=-0.5 + (n - 1) * 0.25,
                    angle_increment=0.25,
                    time_increment=0.001,
                    scan_time=0.1,
                    range_min=0.1,
                    range_max=30.0,
                    ranges=np.array(r, np.float32),
                    intensities=np.zeros(0, np.float32),
                )
            )
    odoms = []
    for j in range(8):
        t = 99.95 + 0.05 * j
        pose = T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=t - 100.0, y=2.0, z=0.0), orientation=_yaw_q(ts, 0.2)
        )
        odoms.append(
            (
                t,
                T["nav_msgs/msg/Odometry"](
                    header=header(t, "odom"),
                    child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](
                        twist=T["geometry_msgs/msg/Twist"](
                            linear=v3(x=1.0, y=0.0, z=0.0), angular=v3(x=0, y=0, z=0)
                        ),
                        covariance=np.zeros(36),
                    ),
                ),
            )
        )
    if ros1:
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
        kw = lambda topic, typ: {"typestore": ts}  # noqa: E731
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        kw = lambda topic, typ: {"typestore": ts}  # noqa: E731
    with writer:
        if tf_static:
            c = writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", **kw(0, 0))
            writer.write(
                c, int(99.9e9), ser(T["tf2_msgs/msg/TFMessage"](transforms=statics), "tf2_msgs/msg/TFMessage")
            )
        c_odom = writer.add_connection("/wheel_odom", "nav_msgs/msg/Odometry", **kw(0, 0))
        for t, msg in odoms:
            writer.write(c_odom, int(round(t * 1e9)), ser(msg, "nav_msgs/msg/Odometry"))
        for f in scans:
            c = writer.add_connection(f"/{f}/scan", "sensor_msgs/msg/LaserScan", **kw(0, 0))
            for msg in scans[f]:
                writer.write(
                    c,
                    msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                    ser(msg, "sensor_msgs/msg/LaserScan"),
                )
    return path


@pytest.mark.parametrize("ros1", [True, False], ids=["ros1", "ros2"])
def test_user_recording_merged_with_tf_static_mounts(tmp_path, ros1):
    bag = write_recording(tmp_path / ("rec.bag" if ros1 else "rec"), ros1)
    notes = []
    with pytest.warns(
        SlamfdWarning, match=r"no --pose: the reference poses are the odometry \(/wheel_odom\)"
    ):
        out = import_bag(
            bag,
            tmp_path / "rec.h5",
            scans=["/laser_a/scan", "/laser_b/scan"],
            odom="/wheel_odom",
            say=notes.append,
        )
    with open_dataset(out) as ds:
        assert len(ds) == 3
        t = ds.frames["t"]
        np.testing.assert_allclose(t, [100.0, 100.1, 100.2], atol=1e-9)
        # odometry interpolated at the frame times; no --pose: the pose is the odometry
        np.testing.assert_allclose(ds.frames["odom"], np.c_[t - 100.0, [2.0] * 3, [0.2] * 3], atol=1e-9)
        assert np.array_equal(ds.frames["pose"], ds.frames["odom"])
        assert ds.sensors["names"] == ["laser_a", "laser_b"]
        np.testing.assert_allclose(ds.sensors["mount_poses"], [[1, 0, math.pi / 2], [-1, 0, 0]], atol=1e-12)
        for k in range(3):
            f = ds.frame(k)
            # laser_a: ranges 1 and 2 + k at -0.5 and -0.25 rad (inf: no return, 0.05: below range_min);
            # laser_b (upside down): 3 m at -0.5 rad, mirrored into the base frame; NaN is no return
            assert f["sensor"].tolist() == [0, 0, 1]
            assert f["range"].tolist() == [1.0, 2.0 + k, 3.0]
            np.testing.assert_allclose(f["angle"], [-0.5, -0.25, -0.5], atol=1e-7)
            a = np.array([-0.5, -0.25]) + math.pi / 2
            r = np.array([1.0, 2.0 + k])
            want = np.r_[
                np.c_[1 + r * np.cos(a), r * np.sin(a)], [[-1 + 3 * math.cos(0.5), 3 * math.sin(0.5)]]
            ]
            np.testing.assert_allclose(f["xy"], want, atol=1e-5)
            np.testing.assert_allclose(f["stamp"], t[k] + np.array([0.0, 0.001, 0.002]), atol=1e-9)


def test_a_single_scan_without_mount_sits_at_the_robot_origin(tmp_path):
    bag = write_recording(tmp_path / "nomount.bag", ros1=True, tf_static=False)
    notes = []
    out = import_bag(bag, tmp_path / "a.h5", scans=["/laser_a/scan"], say=notes.append)
    with open_dataset(out) as ds:
        f = ds.frame(0)
        np.testing.assert_allclose(
            f["xy"], np.c_[[1.0, 2.0] * np.cos([-0.5, -0.25]), [1.0, 2.0] * np.sin([-0.5, -0.25])], atol=1e-6
        )
        assert np.all(ds.frames["pose"] == 0)
    assert any("robot origin" in n for n in notes)
    match = r"no /tf_static chain from base_link to 'laser_a'.*frames: none"
    with pytest.raises(rosbag.InputError, match=match):
        import_bag(bag, tmp_path / "b.h5", scans=["/laser_a/scan", "/laser_b/scan"])


def test_nearest_within_picks_the_closest_time_or_none():
    stamps = np.array([0.30, 0.10, 0.20, 0.52])  # unsorted
    got = rosbag.nearest_within(np.array([0.0, 0.11, 0.26, 0.41, 0.9]), stamps, 0.05)
    assert got.tolist() == [-1, 1, 0, -1, -1]
    assert rosbag.nearest_within(np.array([0.5, 0.55]), stamps, 0.05).tolist() == [3, 3]
    assert rosbag.nearest_within(np.array([1.0]), np.zeros(0), 1.0).tolist() == [-1]


def test_labeler_signals_are_checked(tmp_path):
    bag = write_recording(tmp_path / "rec.bag", ros1=True)

    def short(scans, poses, odom, t, origin):
        return {
            "crb_sigma_xy": np.zeros(2),
            "crb_sigma_yaw": np.zeros(3),
            "ambiguity": np.zeros(3),
            "match_error": np.zeros((3, 2)),
        }

    with pytest.raises(rosbag.SlamfdError, match=r"crb_sigma_xy has shape \(2,\), but 3 frames need \(3,\)"):
        import_bag(bag, tmp_path / "x.h5", scans=["/laser_a/scan"], labeler=short)

    def origin_seen(scans, poses, odom, t, origin):
        assert len(scans) == 3 and np.allclose(origin, [1.0, 0.0])
        return {
            "crb_sigma_xy": np.array([0.0, 1.0, 0.0]),
            "crb_sigma_yaw": np.zeros(3),
            "ambiguity": np.zeros(3),
            "match_error": np.zeros((3, 2)),
        }

    out = import_bag(bag, tmp_path / "y.h5", scans=["/laser_a/scan", "/laser_b/scan"], labeler=origin_seen)
    with open_dataset(out) as ds:
        assert ds.frames["label"].tolist() == [1, -1, 1]  # 1 m of crb sigma fails the default rule


def test_bad_topics_list_the_topics_the_bag_has(tmp_path, capsys):
    bag = write_recording(tmp_path / "rec.bag", ros1=True)
    listing = "/laser_a/scan (sensor_msgs/msg/LaserScan, 3)"
    with pytest.raises(rosbag.InputError, match=r"--scan /scan: no such topic; the bag has: .*") as err:
        import_bag(bag, tmp_path / "x.h5", scans=["/scan"])
    assert listing in str(err.value) and "/wheel_odom (nav_msgs/msg/Odometry, 8)" in str(err.value)
    with pytest.raises(rosbag.InputError, match="--scan /wheel_odom holds nav_msgs/msg/Odometry, not "):
        import_bag(bag, tmp_path / "x.h5", scans=["/wheel_odom"])
    with pytest.raises(rosbag.InputError, match="--odom /laser_b/scan holds sensor_msgs/msg/LaserScan"):
        import_bag(bag, tmp_path / "x.h5", scans=["/laser_a/scan"], odom="/laser_b/scan")
    assert cli_main(["import-bag", str(bag), "--scan", "/nope", "--out", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "/nope: no such topic" in err[0] and listing in err[0]
    assert (
        cli_main(
            ["import-bag", str(tmp_path / "missing.bag"), "--scan", "/s", "--out", str(tmp_path / "x.h5")]
        )
        == 2
    )
    assert "no such bag" in capsys.readouterr().err
    (tmp_path / "junk.bag").write_bytes(b"#ROSBAG V2.0\nnot a bag")
    assert cli_main(["bag-info", str(tmp_path / "junk.bag")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "junk.bag: not a readable ROS bag" in err[0]
    info = bag_info(bag)
    assert info["storage"] == "rosbag1" and info["messages"] == 15
    assert info["topics"]["/laser_a/scan"] == ("sensor_msgs/msg/LaserScan", 3, "ros1")
    assert not (tmp_path / "x.h5").exists()


def test_an_odometry_that_never_moves_is_refused(tmp_path, monkeypatch):
    bag = write_recording(tmp_path / "rec", False)
    monkeypatch.setattr(rosbag, "_poses_at", lambda reader, topic, typ, t: (np.zeros((len(t), 3)), 0))
    with pytest.raises(
        rosbag.InputError, match=r"^/wheel_odom: the odometry never moves over the 3 frames \(every pose "
    ):
        import_bag(bag, tmp_path / "rec.h5", scans=["/laser_a/scan"], odom="/wheel_odom")
    assert not (tmp_path / "rec.h5").exists()
