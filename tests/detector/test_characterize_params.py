"""The characterization thresholds are packed and read by name: pack_params and the kernel agree."""

import inspect
import re

from detector import characterize
from detector.characterize import CharacterizeParams, _read_params, pack_params
from detector.config import DetectorConfig

# a config whose packed thresholds all differ, so that two swapped fields cannot agree by accident
DISTINCT = dict(
    sigma=0.071,
    tau1=0.052,
    tau2=0.83,
    circle_max_radius=417.0,
    spline_bandwidth=0.37,
    spline_min_neighbours=5.0,
    smooth_tau1=0.091,
    smooth_tau2=0.61,
    noisy_tau1=0.27,
    noisy_tau2=0.33,
    spline_samples=3,
    spline_window=6,
    min_line_length=1.3,
)


def test_the_distinct_config_sets_every_packed_field():
    assert set(DISTINCT) == set(CharacterizeParams._fields)
    assert len(set(DISTINCT.values())) == len(DISTINCT)


def test_pack_params_round_trips_through_the_kernel_reader_by_name():
    cfg = DetectorConfig(**DISTINCT)
    got = _read_params(pack_params(cfg))
    for name in CharacterizeParams._fields:
        assert getattr(got, name) == getattr(cfg, name) == DISTINCT[name], name


def test_the_kernel_reads_the_array_only_through_the_reader_and_uses_every_field():
    src = inspect.getsource(characterize)
    reader = inspect.getsource(_read_params.py_func)
    # every positional read of the array is in the reader, which maps element k to field k
    assert src.count("params[") == reader.count("params[") == len(CharacterizeParams._fields)
    assert [int(k) for k in re.findall(r"params\[(\d+)\]", reader)] == list(
        range(len(CharacterizeParams._fields))
    )
    kernel = src.replace(inspect.getsource(CharacterizeParams), "").replace(
        inspect.getsource(pack_params), ""
    )
    for name in CharacterizeParams._fields:
        assert re.search(rf"\.{name}\b", kernel), f"{name} is packed but never read"
