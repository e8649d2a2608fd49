"""The detector on real laser scans (CARMEN logs of the Intel lab and ACES), which nobody simulated."""

import gzip

import numpy as np
import pytest

from detector import SceneDescriptors
from realdata.carmen import read_carmen
from slamfd.core.errors import DatasetError
from tests.common import CARMEN

needs_logs = pytest.mark.skipif(
    not (CARMEN / "intel-corrected.log.gz").is_file(),
    reason=f"the real CARMEN logs are not in {CARMEN} (a user's fresh checkout has no ../shared)",
)


@pytest.fixture(scope="module")
def intel():
    return read_carmen(CARMEN / "intel-corrected.log.gz")


@needs_logs
def test_reader_gives_every_scan_in_the_robot_frame(intel):
    assert len(intel) == 910
    first = intel[0]
    # the first readings of the Intel log start at 1.09 m on the right (bearing -90 deg)
    assert first.range[0] == pytest.approx(1.09)
    np.testing.assert_allclose(first.xy[0], [0.0, -1.09], atol=1e-12)
    np.testing.assert_allclose(np.hypot(*first.xy.T), first.range)
    # the no-return code (81.83 m, the log's maximum) is dropped, nothing else is
    assert max(s.range.max() for s in intel) < 81.83
    assert sum(s.range.size for s in intel) == 910 * 180 - 4172  # 4172 no-return readings (awk count)
    # these poses were corrected by SLAM and equal the odometry fields
    np.testing.assert_array_equal(intel[5].pose, intel[5].odom)


@needs_logs
def test_descriptors_on_real_scans_keep_their_invariants(intel):
    scans = [s.xy for s in intel[::5]]
    X = SceneDescriptors().transform(scans)
    assert X.shape == (len(scans), 20)
    assert np.isfinite(X).all()
    d = {f"d{i + 1}": X[:, i] for i in range(20)}
    np.testing.assert_array_equal(d["d3"], [len(s) for s in scans])
    # every point is in exactly one element or isolated, every element in exactly one class
    np.testing.assert_array_equal(d["d3"], d["d4"] + d["d6"])
    np.testing.assert_array_equal(d["d5"], d["d7"] + d["d9"] + d["d11"] + d["d13"] + d["d15"])
    np.testing.assert_array_equal(d["d6"], d["d8"] + d["d10"] + d["d12"] + d["d14"] + d["d16"])
    assert (d["d17"] <= d["d7"]).all() and (d["d19"] <= d["d9"]).all()
    assert ((d["d1"] >= 0) & (d["d1"] < np.pi)).all()  # an arc of the pi-periodic circle of inclines
    # an office building seen from its corridors: walls as line-segments in most scans (measured 0.80 of
    # every fifth scan with the Lux-tuned default config; SICK beams here are 1 degree apart)
    assert np.mean(d["d7"] >= 1) > 0.75


@needs_logs
def test_aces_log_reads_too():
    scans = read_carmen(CARMEN / "aces-corrected.log.gz")
    assert len(scans) == 440
    assert all(s.xy.shape[1] == 2 and np.isfinite(s.xy).all() for s in scans)


def test_malformed_log_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.log.gz"
    with gzip.open(bad, "wt") as fh:
        fh.write("# comment\nFLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.5 host 1.5\nFLASER 3 1.0 oops\n")
    with pytest.raises(DatasetError, match=r"bad\.log\.gz:3: malformed FLASER line"):
        read_carmen(bad)
    good = tmp_path / "good.log"
    good.write_text("FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.5 host 1.5\n")
    (scan,) = read_carmen(good, max_range=10.0)
    np.testing.assert_allclose(np.degrees(scan.angle), [-90.0, -30.0, 30.0])
    assert scan.t == 1.5
    with pytest.raises(DatasetError, match="no such CARMEN log"):
        read_carmen(tmp_path / "missing.log")
