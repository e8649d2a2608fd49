"""Real CARMEN logs: the reader of every record type, its errors, and ``slamfd import-carmen``."""

from __future__ import annotations

import csv
import functools
import gzip
import math
import zipfile
from importlib import resources

import numpy as np
import pytest
import yaml

from realdata.carmen import RECORD_TYPES, compose, read_carmen, read_log
from realdata.importer import fill_times, import_carmen, log_name
from slamfd.cli import main
from slamfd.core.dataset import open_dataset
from slamfd.core.errors import DatasetError, SlamfdError
from tests.common import CARMEN

R2 = math.sqrt(0.5)


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    if name.endswith(".gz"):
        with gzip.open(path, "wt") as fh:
            fh.write(text)
    else:
        path.write_text(text)
    return path


def polar(r, a, mount=(0.0, 0.0, 0.0)):
    """Expected robot-frame points of ranges r at sensor bearings a, the laser at ``mount``."""
    px, py = np.asarray(r) * np.cos(a), np.asarray(r) * np.sin(a)
    c, s = math.cos(mount[2]), math.sin(mount[2])
    return np.column_stack([mount[0] + c * px - s * py, mount[1] + s * px + c * py])


# ------------------------------------------------------------------------------------------- record types


def test_flaser_old_format_with_a_front_laser_offset(tmp_path):
    log = write(
        tmp_path,
        "f.log",
        "# a comment\n"
        "PARAM robot_frontlaser_offset 0.5 nohost 0\n"
        "FLASER 4 1.0 2.0 0.0 5.0 1.0 2.0 1.5707963267948966 9.0 8.0 0.25 10.5 host 10.6\n"
        "NEFF 15\n",
    )
    clog = read_log(log)
    assert clog.record == "FLASER" and clog.laser == "front" and clog.old_max_range == 5.0
    (s,) = clog.scans
    assert (s.record, s.line, s.t, s.readings) == ("FLASER", 3, 10.5, 4)
    # 4 beams over 180 degrees from -90: -90, -45, 0, 45; 0.0 (no return) and 5.0 (the log's maximum) dropped
    np.testing.assert_allclose(np.degrees(s.angle), [-90.0, -45.0], atol=1e-12)
    np.testing.assert_array_equal(s.range, [1.0, 2.0])
    np.testing.assert_allclose(s.mount, [0.5, 0.0, 0.0])
    np.testing.assert_allclose(s.xy, [[0.5, -1.0], [0.5 + 2 * R2, -2 * R2]], atol=1e-12)
    # x y theta is the laser's pose: the robot is 0.5 m behind it (theta = 90 degrees: along -y)
    np.testing.assert_allclose(s.pose, [1.0, 1.5, math.pi / 2], atol=1e-12)
    np.testing.assert_allclose(s.laser_pose, [1.0, 2.0, math.pi / 2])
    np.testing.assert_array_equal(s.odom, [9.0, 8.0, 0.25])
    # a larger max_range keeps the 5 m reading
    (s,) = read_carmen(log, max_range=10.0)
    np.testing.assert_array_equal(s.range, [1.0, 2.0, 5.0])
    # another field of view: 4 beams over 90 degrees from -45
    (s,) = read_carmen(log, fov=math.pi / 2, max_range=10.0)
    np.testing.assert_allclose(np.degrees(s.angle), [-45.0, -22.5, 22.5], atol=1e-12)  # 0 m at 0 dropped


def test_rlaser_rear_laser_mount_from_params_and_laser_choice(tmp_path):
    text = (
        "PARAM robot_rearlaser_offset -0.3 nohost 0\n"
        "PARAM robot_rearlaser_angular_offset 3.141592653589793 nohost 0\n"
        "RLASER 2 1.0 2.0 0 0 0 0 0 0 3.0 h 3.0\n"
    )
    clog = read_log(write(tmp_path, "r.log", text), fov=math.pi / 2, max_range=5.0)
    assert clog.record == "RLASER" and clog.laser == "rear"  # no front laser: the rear one
    (s,) = clog.scans
    np.testing.assert_allclose(s.mount, [-0.3, 0.0, math.pi])
    np.testing.assert_allclose(np.degrees(s.angle), [-45.0, 0.0], atol=1e-12)
    # the rear laser looks backwards: its -45 degree beam points back-left of the robot
    np.testing.assert_allclose(s.xy, [[-0.3 - R2, R2], [-2.3, 0.0]], atol=1e-12)
    np.testing.assert_allclose(s.pose, [-0.3, 0.0, math.pi], atol=1e-12)  # yaw in (-pi, pi]
    np.testing.assert_allclose(compose(s.pose, s.mount), [0.0, 0.0, 0.0], atol=1e-12)
    # with a front laser in the log too, the front one is taken unless --record says otherwise
    both = write(tmp_path, "fr.log", text + "FLASER 1 1.5 0 0 0 0 0 0 4.0 h 4.0\n")
    assert read_log(both).record == "FLASER"
    assert [s.record for s in read_carmen(both, record="RLASER")] == ["RLASER"]
    with pytest.raises(DatasetError, match=r"fr\.log: no ROBOTLASER1 record .*1 FLASER, 1 RLASER"):
        read_log(both, record="ROBOTLASER1")


def test_robotlaser1_geometry_and_mount_from_the_record(tmp_path):
    text = (
        # 5 readings from -1 rad, 0.5 rad apart, max 10 m; 2 remissions; laser 0.2 m ahead of the robot
        "ROBOTLASER1 0 -1.0 2.0 0.5 10.0 0.01 0 5 1.0 2.0 10.0 11.0 3.0 2 0.5 0.6 "
        "1.2 0.0 0.0 1.0 0.0 0.0 0.1 0.2 0.3 0.4 0.5 100.25 host 0.5\n"
        "VERTEX_SE2 1 0 0 1.5707963267948966\n"
        # robot turned 90 degrees: the laser pose is 0.2 m along +y; no remissions, no timestamp
        "ROBOTLASER1 0 -1.0 2.0 0.5 10.0 0.01 0 1 4.0 0 "
        "0.0 0.2 1.5707963267948966 0.0 0.0 1.5707963267948966 0 0 0 0 0\n"
    )
    clog = read_log(write(tmp_path, "k.g2o", text))
    assert clog.record == "ROBOTLASER1" and clog.old_max_range is None
    a, b = clog.scans
    assert (a.start_angle, a.resolution, a.fov, a.max_range, a.readings) == (-1.0, 0.5, 2.0, 10.0, 5)
    np.testing.assert_array_equal(a.range, [1.0, 2.0, 3.0])  # 10 and 11 >= the record's maximum_range
    np.testing.assert_array_equal(a.angle, [-1.0, -0.5, 1.0])
    np.testing.assert_allclose(a.mount, [0.2, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(a.xy, polar([1.0, 2.0, 3.0], [-1.0, -0.5, 1.0], (0.2, 0.0, 0.0)), atol=1e-12)
    np.testing.assert_array_equal(a.pose, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(a.odom, [1.0, 0.0, 0.0])  # no odometry in the record: its robot pose
    np.testing.assert_array_equal(a.laser_pose, [1.2, 0.0, 0.0])
    assert a.t == 100.25 and a.line == 1
    np.testing.assert_allclose(b.mount, [0.2, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(b.xy, [[0.2 + 4 * math.cos(-1.0), 4 * math.sin(-1.0)]], atol=1e-12)
    assert math.isnan(b.t) and b.line == 3
    # --max-range overrides the record's
    assert read_carmen(write(tmp_path, "k2.log", text), max_range=10.5)[0].range.tolist() == [1, 2, 10, 3]


def test_rawlaser_takes_its_pose_from_interpolated_odom(tmp_path):
    text = (
        "ODOM 0 0 3.0 0 0 0 1.0 h 1.0\n"
        "RAWLASER1 0 -0.5 1.0 0.5 20.0 0.01 0 3 1.0 1.0 25.0 0 2.0 h 2.0\n"
        "ODOM 2 0 -3.0 0 0 0 3.0 h 3.0\n"
        "RAWLASER1 0 -0.5 1.0 0.5 20.0 0.01 0 1 1.0 0 7.0 h 7.0\n"
    )
    a, b = read_carmen(write(tmp_path, "raw.log", text))
    # halfway in time, halfway in x, and the yaw along the short arc through pi (3.0 -> -3.0 + 2 pi)
    np.testing.assert_allclose(a.pose, [1.0, 0.0, math.pi], atol=1e-12)
    np.testing.assert_array_equal(a.odom, a.pose)
    np.testing.assert_array_equal(a.angle, [-0.5, 0.0])
    np.testing.assert_allclose(b.pose, [2.0, 0.0, -3.0])  # after the last ODOM: the last one
    # a RAWLASER1 beside the ROBOTLASER1 of the same scan is not taken twice
    robot = "ROBOTLASER1 0 -0.5 1.0 0.5 20.0 0.01 0 1 1.0 0 1 0 0 1 0 0 0 0 0 0 0 2.0 h 2.0\n"
    clog = read_log(write(tmp_path, "both.log", text + robot))
    assert clog.record == "ROBOTLASER1" and len(clog) == 1
    with pytest.raises(DatasetError, match=r"noodom\.log:1: RAWLASER1 records carry no pose"):
        read_log(write(tmp_path, "noodom.log", text.splitlines()[1] + "\n"))


def test_mixed_old_and_new_front_laser_records_in_log_order(tmp_path):
    text = (
        "FLASER 2 1.0 2.0 0 0 0 0 0 0 1.0 h 1.0\n"
        "ROBOTLASER1 0 -1.0 2.0 1.0 10.0 0.01 0 2 1.0 2.0 0 1 0 0 1 0 0 0 0 0 0 0 2.0 h 2.0\n"
    )
    clog = read_log(write(tmp_path, "mix.log", text))
    assert clog.record == "FLASER+ROBOTLASER1"
    assert [(s.record, s.line) for s in clog.scans] == [("FLASER", 1), ("ROBOTLASER1", 2)]
    assert clog.scans[0].range.tolist() == [1.0]  # the FLASER's maximum: its own largest reading
    assert clog.scans[1].range.tolist() == [1.0, 2.0]  # the ROBOTLASER1's: its maximum_range field


def test_odometry_interpolated_chained_where_odom_restarts_at_every_scan(tmp_path):
    text = (
        "ODOM 0 0 0 0 0 0 0.5 h 0.5\n"
        "ODOM 0.9 0 0 0 0 0 1.0 h 1.0\n"
        "FLASER 1 1.0 1.0 0 0 1.0 0 0 1.0 h 1.0\n"
        "ODOM 1.0 0 0 0 0 0 0 h 0\n"  # restarts at the corrected pose, no timestamp
        "ODOM 2.1 0.1 0 0 0 0 2.0 h 2.0\n"
        "FLASER 1 1.0 2.0 0 0 2.0 0 0 2.0 h 2.0\n"
        "ODOM 2.0 0 0 0 0 0 0 h 0\n"
        "ODOM 2.95 0 0.1 0 0 0 3.0 h 3.0\n"
        "FLASER 1 1.0 3.0 0 0 3.0 0 0 3.0 h 3.0\n"
        "ODOM 3.0 0 0 0 0 0 0 h 0\n"
    )
    clog = read_log(write(tmp_path, "restart.log", text))
    assert clog.odom_restarts and clog.odom_records == 7 and len(clog.odom_t) == 4
    np.testing.assert_array_equal(clog.odometry("record")[0], [[1, 0, 0], [2, 0, 0], [3, 0, 0]])
    interpolated = [[0.9, 0, 0], [2.1, 0.1, 0], [2.95, 0, 0.1]]
    np.testing.assert_array_equal(clog.odometry("interpolate")[0], interpolated)
    odom, why = clog.odometry()
    # the motion since the previous corrected pose, chained: (0.9, 0, 0) + (1.1, 0.1, 0) + (0.95, 0, 0.1)
    np.testing.assert_allclose(odom, [[0.9, 0, 0], [2.0, 0.1, 0], [2.95, 0.1, 0.1]], atol=1e-12)
    assert "restart" in why
    # a continuous ODOM stream is interpolated as it is
    plain = read_log(
        write(
            tmp_path,
            "plain.log",
            "\n".join(line for line in text.splitlines() if not line.endswith(" 0 h 0")) + "\n",
        )
    )
    assert not plain.odom_restarts
    np.testing.assert_array_equal(plain.odometry()[0], clog.odometry("interpolate")[0])


# ----------------------------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "bad, kind",
    [
        ("FLASER 3 1.0 oops", "FLASER"),
        ("FLASER 3 1.0 2.0 3.0 0 0 0 0 0", "FLASER"),  # one pose field short
        ("FLASER -1 0 0 0 0 0 0 1", "FLASER"),
        ("FLASER 2 1.0 nan 0 0 0 0 0 0 1 h 1", "FLASER"),
        ("RLASER x", "RLASER"),
        ("ROBOTLASER1 0 -1.0 2.0 0.5 10.0 0.01 0 5 1 2", "ROBOTLASER1"),
        (
            "ROBOTLASER1 0 -1.0 2.0 0.5 10.0 0.01 0 1 1 0 0 0 0 0 0 0 0 0",
            "ROBOTLASER1",
        ),  # motion fields short
        ("ROBOTLASER1 0 -1.0 2.0 0.5 -1 0.01 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0", "ROBOTLASER1"),  # max range < 0
        ("RAWLASER2 0 -1.0 2.0 0.5 10.0 0.01 0 2 1 1 3 0.1", "RAWLASER2"),
        ("ODOM 1 2", "ODOM"),
        ("ODOM 1 2 x 0 0 0 1 h 1", "ODOM"),
        ("PARAM robot_frontlaser_offset abc nohost 0", "PARAM"),
    ],
)
def test_a_malformed_line_names_the_file_and_its_line(tmp_path, bad, kind):
    text = "# header\nFLASER 1 1.0 0 0 0 0 0 0 1.0 h 1.0\n" + bad + "\nFLASER 1 1.0 0 0 0 0 0 0 2.0 h 2.0\n"
    log = write(tmp_path, "bad.log.gz", text)
    with pytest.raises(DatasetError, match=rf"bad\.log\.gz:3: malformed {kind} line \(") as err:
        read_log(log)
    assert "\n" not in str(err.value)


def test_truncated_or_corrupt_gzip_gives_one_clear_line(tmp_path):
    rng = np.random.default_rng(1)
    lines = [
        f"FLASER 180 {' '.join(f'{r:.2f}' for r in rng.uniform(0.5, 30, 180))} 0 0 0 0 0 0 {k}.0 h {k}.0"
        for k in range(1, 101)
    ]
    good = write(tmp_path, "full.log.gz", "\n".join(lines) + "\n")
    assert len(read_log(good)) == 100
    data = good.read_bytes()
    cut = tmp_path / "cut.log.gz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DatasetError, match=r"cut\.log\.gz: truncated gzip file") as err:
        read_log(cut)
    assert "\n" not in str(err.value)
    bad = tmp_path / "bad.log.gz"
    bad.write_bytes(data[:20] + bytes(200) + data[220:])
    with pytest.raises(DatasetError, match=r"bad\.log\.gz: (corrupt gzip|truncated gzip)"):
        read_log(bad)


def test_logs_without_laser_records_and_missing_logs(tmp_path):
    empty = write(
        tmp_path,
        "empty.log",
        "# nothing\nPARAM robot_frontlaser_offset 0.0 nohost 0\nODOM 0 0 0 0 0 0 1.0 h 1.0\nNEFF 15\n",
    )
    with pytest.raises(DatasetError, match=r"empty\.log: no laser record in this CARMEN log \(looked for FL"):
        read_log(empty)
    with pytest.raises(DatasetError, match="no laser record"):
        read_log(write(tmp_path, "blank.log.gz", ""))
    with pytest.raises(DatasetError, match="no FLASER record in this CARMEN log .*no laser record at all"):
        read_log(empty, record="FLASER")
    with pytest.raises(DatasetError, match="no such CARMEN log"):
        read_log(tmp_path / "missing.log")
    with pytest.raises(SlamfdError, match="unknown CARMEN record type 'LASER5'"):
        read_log(empty, record="LASER5")
    with pytest.raises(SlamfdError, match="fov must be in"):
        read_log(empty, fov=0.0)


def test_a_zip_of_one_log_reads_and_a_zip_of_two_is_refused(tmp_path):
    text = "FLASER 2 1.0 2.0 0 0 0 0 0 0 1.0 h 1.0\n"
    one = tmp_path / "one.g2o.zip"
    with zipfile.ZipFile(one, "w") as zf:
        zf.writestr("one.g2o", text)
        zf.writestr("__MACOSX/._one.g2o", "resource fork")
    assert [s.range.tolist() for s in read_carmen(one, max_range=5)] == [[1.0, 2.0]]
    assert log_name(one) == "one" and log_name("intel-corrected.log.gz") == "intel-corrected"
    two = tmp_path / "two.zip"
    with zipfile.ZipFile(two, "w") as zf:
        zf.writestr("a.log", text)
        zf.writestr("b.log", text)
    with pytest.raises(DatasetError, match=r"two\.zip: a zip archive must hold one CARMEN log, but holds a"):
        read_log(two)


def test_simulator_carmen_still_reexports_the_reader():
    import realdata.carmen

    assert realdata.carmen.read_carmen is realdata.carmen.read_carmen
    assert realdata.carmen.CarmenScan is realdata.carmen.CarmenScan
    assert set(RECORD_TYPES) == {
        "FLASER",
        "RLASER",
        "ROBOTLASER1",
        "ROBOTLASER2",
        "RAWLASER1",
        "RAWLASER2",
        "RAWLASER3",
        "RAWLASER4",
    }


# -------------------------------------------------------------------------------------------- real logs

needs_logs = pytest.mark.skipif(
    not (CARMEN / "intel-corrected.log.gz").is_file(),
    reason=f"the real CARMEN logs are not in {CARMEN} (a user's fresh checkout has no ../shared)",
)


@functools.cache
def shared_log(name: str):
    """The shared log ``name`` as :func:`read_log` reads it, read once for this module's tests (a frozen
    :class:`CarmenLog`: the tests only read it; intel and aces are each asserted by two tests)."""
    return read_log(CARMEN / name)


@needs_logs
@pytest.mark.parametrize(
    "name, scans, returns, no_return",
    [
        ("intel-corrected.log.gz", 910, 159628, 81.83),  # 910 * 180 - 4172 readings at 81.83 m (awk count)
        ("aces-corrected.log.gz", 440, 78580, 50.0),  # 440 * 180 - 620 readings at 50 m
    ],
)
def test_real_radish_logs_scan_and_return_counts(name, scans, returns, no_return):
    clog = shared_log(name)
    assert len(clog) == scans and clog.record == "FLASER"
    assert sum(s.range.size for s in clog.scans) == returns
    assert clog.old_max_range == no_return
    assert all(s.readings == 180 for s in clog.scans)
    assert clog.odom_restarts  # their ODOM stream restarts at every corrected pose
    odom, _ = clog.odometry()
    assert np.isfinite(odom).all() and not np.array_equal(odom, [s.pose for s in clog.scans])


def test_mit_killian_court_robotlaser1_from_rtb_data():
    path = resources.files("rtbdata") / "data" / "killian.g2o.zip"  # rtb-data, a test dependency, ships it
    clog = read_log(str(path))
    assert clog.record == "ROBOTLASER1" and len(clog) == 3873
    assert sum(s.range.size for s in clog.scans) == 687452  # 3873 * 180 - 9688 readings >= 50 m
    s = clog.scans[0]
    assert (s.readings, s.start_angle, s.resolution, s.max_range) == (180, -1.570796, 0.017453, 50.0)
    np.testing.assert_array_equal(s.pose, [1.96, 37.867, -2.012385])
    assert max(np.abs(sc.mount).max() for sc in clog.scans) < 1e-6  # laser pose = robot pose in this log


# ------------------------------------------------------------------------------------------ import


def room_log(tmp_path, name="room.log") -> tuple:
    """A hand-made log: 4 FLASER scans of a 10 m x 6 m room, laser 0.1 m ahead, ODOM at 3 scan times."""
    poses = np.array([[0.0, 0.0, 0.0], [0.5, 0.1, 0.1], [1.0, 0.2, 0.2], [1.4, 0.2, 0.25]])
    times = [10.0, 10.5, 11.0, 20.0]
    lines = ["PARAM robot_frontlaser_offset 0.1 nohost 0"]
    bearings = -math.pi / 2 + math.pi * np.arange(180) / 180
    ranges = []
    for k, (x, y, th) in enumerate(poses.tolist()):
        lx, ly = x + 0.1 * math.cos(th), y + 0.1 * math.sin(th)
        d = np.c_[np.cos(th + bearings), np.sin(th + bearings)]
        with np.errstate(divide="ignore"):
            hits = np.stack(
                [(6 - lx) / d[:, 0], (-4 - lx) / d[:, 0], (3 - ly) / d[:, 1], (-3 - ly) / d[:, 1]]
            )
        r = np.round(np.where(hits > 0, hits, np.inf).min(axis=0), 2)
        r[[10, 11, 100]] = 81.83  # no return
        ranges.append(r)
        lines.append(f"ODOM {x + 0.01} {y} {th} 0 0 0 {times[k]} h {times[k]}" if k < 3 else "NEFF 1")
        lines.append(
            f"FLASER 180 {' '.join(f'{v:.2f}' for v in r)} {lx!r} {ly!r} {th!r} {x!r} {y!r} {th!r} "
            f"{times[k]} h {times[k]}"
        )
    return write(tmp_path, name, "\n".join(lines) + "\n"), poses, np.array(times), ranges


def test_import_round_trip_frames_beams_rig_and_commands(tmp_path, capsys):
    log, poses, times, ranges = room_log(tmp_path)
    out = import_carmen(log, tmp_path / "room.h5")
    with open_dataset(out) as ds:
        F = len(ds)
        assert F == 4
        np.testing.assert_array_equal(ds.frames["t"], times)
        np.testing.assert_allclose(ds.frames["pose"], poses, atol=1e-12)
        # ODOM covers the first three scans (x + 0.01); the fourth is beyond it: its record's odometry
        shift = np.array([[0.01, 0, 0]] * 3 + [[0, 0, 0]])
        np.testing.assert_allclose(ds.frames["odom"], poses + shift, atol=1e-12)
        np.testing.assert_array_equal(ds.frames["label"], [1, 1, 1, 1])
        for key in ("crb_sigma_xy", "crb_sigma_yaw", "ambiguity", "match_error"):
            assert np.isnan(ds.frames[key]).all()
        np.testing.assert_array_equal(ds.frames["index"], np.arange(4))
        assert set(ds.frames["family"].tolist()) == {"room"} and not ds.frames["semantic"].any()
        (seq,) = ds.sequences
        assert (seq["name"], seq["family"], seq["split"], seq["frames"]) == ("room", "real", "test", 4)
        spec = yaml.safe_load(ds.attrs["spec"])
        assert (spec["log"], spec["record"], spec["fov_deg"], spec["max_range"]) == (
            "room.log",
            "FLASER",
            180.0,
            81.83,
        )
        assert spec["name"] == "room" and spec["frames"] == 4
        assert ds.sensors["names"] == ["front"]
        np.testing.assert_allclose(ds.sensors["mount_poses"], [[0.1, 0.0, 0.0]])
        bearings = -math.pi / 2 + math.pi * np.arange(180) / 180
        total = 0
        for k in range(F):
            keep = (ranges[k] > 0) & (ranges[k] < 81.83)
            beams = ds.frame(k)
            np.testing.assert_array_equal(beams["range"], ranges[k][keep].astype(np.float32))
            np.testing.assert_array_equal(beams["angle"], bearings[keep].astype(np.float32))
            np.testing.assert_allclose(
                beams["xy"], polar(ranges[k][keep], bearings[keep], (0.1, 0, 0)), rtol=0, atol=1e-6
            )
            np.testing.assert_array_equal(beams["stamp"], np.full(keep.sum(), times[k]))
            assert not beams["sensor"].any() and not beams["echo"].any() and not beams["kind"].any()
            assert (beams["object"] == -1).all() and np.isnan(beams["normal"]).all()
            total += int(keep.sum())
        assert ds.n_beams == total == 4 * 177
    assert main(["info", str(out)]) == 0
    assert "room [test]" in capsys.readouterr().out
    assert main(["describe", str(out), "--quiet"]) == 0
    csv_path = tmp_path / "pred.csv"
    assert main(["predict", "rules", str(out), "--out", str(csv_path), "--quiet"]) == 0
    rows = list(csv.DictReader(csv_path.open()))
    assert [int(r["frame"]) for r in rows] == [0, 1, 2, 3]
    assert {int(r["decision"]) for r in rows} <= {-1, 1}


def test_a_labeler_gives_signals_and_labels_by_the_default_rule(tmp_path):
    log, poses, times, _ = room_log(tmp_path)
    seen = {}

    def labeler(scans, p, o, t, origin=None):
        seen.update(n=len(scans), poses=p, t=t, origin=origin, first=scans[0])
        F = len(scans)
        return {
            "crb_sigma_xy": np.array([0.0, 1.0, 0.0, np.nan]),
            "crb_sigma_yaw": np.zeros(F),
            "ambiguity": np.zeros(F),
            "match_error": np.zeros((F, 2)),
        }

    out = import_carmen(log, tmp_path / "l.h5", labeler=labeler, split="train")
    assert seen["n"] == 4 and seen["first"].dtype == np.float64
    np.testing.assert_allclose(seen["poses"], poses, atol=1e-12)
    np.testing.assert_array_equal(seen["t"], times)
    np.testing.assert_allclose(seen["origin"], [0.1, 0.0])
    with open_dataset(out) as ds:
        np.testing.assert_array_equal(ds.frames["label"], [1, -1, 1, 1])
        np.testing.assert_array_equal(ds.frames["crb_sigma_xy"], [0.0, 1.0, 0.0, np.nan])
        assert ds.sequences[0]["split"] == "train"
        assert "labeler" in yaml.safe_load(ds.attrs["spec"])["labels"]
    with pytest.raises(SlamfdError, match="gave no 'crb_sigma_yaw'"):
        import_carmen(log, tmp_path / "x.h5", labeler=lambda s, p, o, t: {"crb_sigma_xy": np.zeros(4)})
    assert not (tmp_path / "x.h5").exists()


def test_times_missing_or_zero_follow_the_index(tmp_path):
    t, filled, period = fill_times([0.0, 10.0, 0.0, 12.0, np.nan])
    np.testing.assert_array_equal(t, [9.0, 10.0, 11.0, 12.0, 13.0])
    assert (filled, period) == (3, 1.0)
    np.testing.assert_array_equal(fill_times([0, 0, 0], period=0.5)[0], [0.0, 0.5, 1.0])
    log = write(tmp_path, "zero.log", "FLASER 1 1.0 0 0 0 0 0 0 0 h 0\nFLASER 1 1.0 0 0 0 0 0 0\n")
    notes = []
    out = import_carmen(log, tmp_path / "zero.h5", period=0.2, say=notes.append)
    with open_dataset(out) as ds:
        np.testing.assert_array_equal(ds.frames["t"], [0.0, 0.2])
    assert "2 of 2 records have no timestamp" in notes[0]


def test_cli_import_carmen_refuses_an_existing_out_and_names_bad_input(tmp_path, capsys):
    log, *_ = room_log(tmp_path)
    out = tmp_path / "cli.h5"
    assert main(["import-carmen", str(log), "--out", str(out), "--no-labels", "--split", "none"]) == 0
    text = capsys.readouterr().out
    assert "4 frames, 708 returns of FLASER (front laser)" in text and "every label +1" in text
    with open_dataset(out) as ds:
        assert ds.sequences[0]["split"] == ""
    assert main(["import-carmen", str(log), "--out", str(out), "--no-labels"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("cli.h5: exists; --force replaces it") and "\n" not in err
    assert main(["import-carmen", str(log), "--out", str(out), "--no-labels", "--force"]) == 0
    capsys.readouterr()
    bad = write(tmp_path, "bad.log", "FLASER 2 1.0\n")
    assert main(["import-carmen", str(bad), "--out", str(tmp_path / "b.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.log:1: malformed FLASER line" in err and "\n" not in err
    assert not (tmp_path / "b.h5").exists()
    assert main(["import-carmen", str(tmp_path / "nope.log"), "--out", str(tmp_path / "n.h5")]) == 2
    assert "no such CARMEN log" in capsys.readouterr().err
    assert main(["import-carmen", str(log), "--out", str(tmp_path / "no" / "dir.h5")]) == 2
    err = capsys.readouterr().err
    assert "no/dir.h5: the folder" in err and err.rstrip().endswith("does not exist")
    with pytest.raises(SystemExit):
        main(["import-carmen", str(log), "--out", str(out), "--fov", "400"])
    with pytest.raises(SystemExit):
        main(["import-carmen", str(log), "--out", str(out), "--record", "LASER9"])


def test_cli_labels_with_realdata_labels(tmp_path, capsys):
    from realdata import labels
    from realdata.commands import default_labeler

    log, *_ = room_log(tmp_path)
    assert default_labeler() is labels.label_signals
    assert main(["import-carmen", str(log), "--out", str(tmp_path / "lab.h5")]) == 0
    assert "labeled by the default rule" in capsys.readouterr().out
    with open_dataset(tmp_path / "lab.h5") as ds:
        assert set(ds.frames["label"].tolist()) <= {-1, 1}
        assert yaml.safe_load(ds.attrs["spec"])["labels"] == "realdata.labels.label_signals"


@needs_logs
def test_cli_imports_the_intel_log(tmp_path, capsys):
    out = tmp_path / "intel.h5"
    log = CARMEN / "intel-corrected.log.gz"
    assert main(["import-carmen", str(log), "--out", str(out), "--no-labels"]) == 0
    with open_dataset(out) as ds:
        assert len(ds) == 910 and ds.n_beams == 159628
        assert ds.sequences[0]["name"] == "intel-corrected"
        assert np.isfinite(ds.frames["odom"]).all()


# ------------------------------------------------------------------------------------ the odometry check


def _flaser(x: float, t: float) -> str:
    """One FLASER line: one beam, the corrected pose (x, 0, 0), its own odometry fields the same."""
    return f"FLASER 1 1.0 {x} 0 0 {x} 0 0 {t} h {t}\n"


def test_auto_odometry_reads_odom_in_log_order_where_their_timestamps_cannot_be_interpolated(tmp_path):
    # every timestamp is the same coarse number (as belgioioso's 1.01893e+09): interpolating the ODOM
    # records at the scan times gives one pose, an odometry that never moves; the last ODOM line before
    # each scan moves with the robot, 1.1 m a scan against the corrected poses' 1.0 m
    text = "".join(f"ODOM {-5 + 1.1 * k} 7 0 0 0 0 100.0 h 100.0\n" + _flaser(k, 100.0) for k in range(5))
    clog = read_log(write(tmp_path, "coarse.log", text))
    assert not clog.odom_restarts
    assert np.ptp(clog.odometry("interpolate")[0], axis=0).max() == 0.0
    choice = clog.choose_odometry()
    assert choice.reading == "preceding" and choice.agrees and not choice.is_pose
    np.testing.assert_allclose(choice.odom, [[-5 + 1.1 * k, 7, 0] for k in range(5)], atol=1e-12)
    assert choice.step == pytest.approx(1.1) and choice.pose_step == pytest.approx(1.0)
    assert list(choice.refused) == ["interpolate"] and choice.refused["interpolate"] == 0.0
    assert "not interpolate (median step 0 m)" in choice.note


def test_auto_odometry_refuses_a_log_whose_odometry_never_agrees_in_one_line(tmp_path):
    # ODOM steps 20 times the corrected poses' (20 m a scan against 1 m) and the records' own odometry
    # fields 76 m a scan: no reading agrees
    text = "".join(
        f"ODOM {20.0 * k} 0 0 0 0 0 {k + 1}.0 h 0\n"
        + f"FLASER 1 1.0 {k} 0 0 {76.0 * k} 0 0 {k + 1}.0 h {k + 1}.0\n"
        for k in range(4)
    )
    clog = read_log(write(tmp_path, "scaled.log", text))
    with pytest.raises(DatasetError) as err:
        clog.choose_odometry()
    msg = str(err.value)
    assert "\n" not in msg and "median step 1 m" in msg
    assert "interpolate 20 m" in msg and "preceding 20 m" in msg and "record 76 m" in msg
    # a named reading is taken as it is, its note saying that it disagrees
    odom, note = clog.odometry("interpolate")
    np.testing.assert_allclose(odom[:, 0], [0, 20, 40, 60])
    assert "which disagrees" in note
    with pytest.raises(DatasetError, match="no odometry reading agrees"):
        import_carmen(write(tmp_path, "scaled2.log", text), tmp_path / "x.h5", labeler=None)
    assert not (tmp_path / "x.h5").exists()
    with pytest.raises(SlamfdError, match="no 'chained' odometry reading"):
        clog.odometry("chained")  # its ODOM stream does not restart at the scans


def test_odometry_that_is_the_corrected_pose_is_taken_and_said_so(tmp_path):
    clog = read_log(write(tmp_path, "nood.log", "".join(_flaser(0.5 * k, k + 1.0) for k in range(4))))
    choice = clog.choose_odometry()
    assert choice.reading == "record" and choice.is_pose and choice.agrees
    assert "no odometry error of its own" in choice.note


def test_steps_agree_bounds():
    from realdata.carmen import steps_agree

    assert steps_agree(0.7, 1.0) and steps_agree(1.4, 1.0) and not steps_agree(0.69, 1.0)
    assert not steps_agree(1.41, 1.0) and not steps_agree(0.0, 0.456)
    assert steps_agree(0.0, 0.001) and not steps_agree(0.5, 0.001)  # a robot that stands
    assert steps_agree(float("nan"), 1.0)  # fewer than two scans: nothing to compare


@needs_logs
@pytest.mark.parametrize(
    "name, reading, is_pose",
    [
        ("acapulco", "chained", False),
        ("aces", "chained", False),
        ("belgioioso", "preceding", False),  # coarse timestamps: interpolated, its odometry never moves
        ("edmonton", "chained", False),
        ("fhw", "chained", False),
        ("freiburg-101", "interpolate", False),
        ("intel", "chained", False),
        # one ODOM line a scan, right after it and holding its pose, and no scan timestamp: the log
        # carries no odometry of its own (the preceding line is the previous scan's pose)
        ("orebro", "chained", True),
        ("seattle", "chained", False),
    ],
)
def test_every_shared_log_reads_an_odometry_that_agrees_with_its_corrected_poses(name, reading, is_pose):
    clog = shared_log(f"{name}-corrected.log.gz")
    choice = clog.choose_odometry()
    assert (choice.reading, choice.is_pose) == (reading, is_pose)
    assert 0.7 <= choice.step / choice.pose_step <= 1.4


def test_skip_bad_lines_skips_and_counts_garbage_and_a_cut_last_line(tmp_path, capsys):
    path, poses, times, ranges = room_log(tmp_path)
    text = path.read_text().splitlines()
    # a garbage line after the PARAM line, and the last FLASER record cut in the middle of its readings
    damaged = [text[0], "FLASER 180 1.0 2.0 garbage", *text[1:-1], text[-1][: len(text[-1]) // 3]]
    bad = write(tmp_path, "bad.log", "\n".join(damaged))
    with pytest.raises(
        DatasetError, match=r":2: malformed FLASER line .*; --skip-bad-lines skips such lines$"
    ):
        read_log(bad)
    clog = read_log(bad, skip_bad_lines=True)
    assert clog.skipped_lines == (2, len(damaged))
    whole = read_log(path)
    assert whole.skipped_lines == () and len(whole) == 4 and len(clog) == 3
    assert clog.counts["FLASER"] == 3  # a skipped record is not counted
    for a, b in zip(clog.scans, whole.scans[:3], strict=True):  # the good lines read as in the whole log
        np.testing.assert_array_equal(a.xy, b.xy)
        np.testing.assert_array_equal(a.pose, b.pose)
    out = tmp_path / "bad.h5"
    assert main(["import-carmen", str(bad), "--out", str(out)]) == 2
    assert "--skip-bad-lines skips such lines" in capsys.readouterr().err and not out.exists()
    assert main(["import-carmen", str(bad), "--out", str(out), "--skip-bad-lines", "--no-labels"]) == 0
    err = capsys.readouterr().err
    assert "skipped 2 malformed lines of bad.log (the first: line 2)" in err
    with open_dataset(out) as ds:
        assert len(ds) == 3 and "skipped_lines: 2" in str(ds.attrs["spec"])
