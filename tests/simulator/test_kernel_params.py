"""The ray caster's parameters are packed and read by name: the packing side and the kernel agree."""

import dataclasses
import inspect
import re

from simulator import Simulator, raycast
from simulator.raycast import CastParams, CastTables, SceneIndex, _read_params, cast_frame

from .util import scene, wall_x


def test_cast_tables_are_the_kernel_parameters_in_their_order():
    names = list(inspect.signature(cast_frame.py_func).parameters)
    assert names == ["pose0", "pose1", "t0", "sweep", *CastTables._fields, "seed"]


def test_the_kernel_reads_its_settings_only_through_the_named_reader():
    src = inspect.getsource(cast_frame.py_func)
    assert src.count("_read_params(params)") == 1
    assert "params[" not in src


def test_cast_params_round_trip_through_the_kernel_reader():
    # distinct values, so that two swapped fields cannot agree by accident
    want = CastParams(*(0.5 + k for k in range(len(CastParams._fields))))
    got = _read_params(want.array())
    assert tuple(got) == tuple(want)
    assert all(getattr(got, f) == getattr(want, f) for f in CastParams._fields)


def test_the_simulator_packs_each_setting_under_its_name():
    sensor = dict(
        min_range=0.7,
        range_noise=0.031,
        quantization=0.013,
        dropout=0.07,
        grazing_limit=60.0,
        max_echoes=2,
        echo_gap=1.9,
        max_range=77.0,
        focused=True,
        exact=False,
    )
    sim = Simulator(scene([wall_x(5.0)], **sensor))
    cfg = sim.config.effective
    p = CastParams(*sim.params)
    assert p.min_range == cfg.min_range == 0.7
    assert p.range_noise == cfg.range_noise == 0.031
    assert p.quantization == cfg.quantization == 0.013
    assert p.dropout == cfg.dropout == 0.07
    assert abs(p.cos_grazing_limit - 0.5) < 1e-15
    assert p.max_echoes == cfg.max_echoes == 2
    assert p.echo_gap == cfg.echo_gap == 1.9
    assert p.max_range == cfg.max_range == 77.0
    assert p.reach == sim.object_rmax.max() > 0.0
    assert p.uniform_fan == 0.0  # the focused fan is not uniform
    assert sim._tables.params is sim.params
    # the scene's arrays are the SceneIndex's of the same names, the fan's the simulator's
    for f in dataclasses.fields(SceneIndex):
        if f.name in CastTables._fields:
            assert getattr(sim._tables, f.name) is getattr(sim.index, f.name), f.name
    assert sim._tables.mounts is sim.rig.mounts
    assert sim._tables.beam_angle is sim.angles
    assert sim._tables.frac is sim.frac
    assert sim._tables.object_rmax is sim.object_rmax


def test_every_cast_setting_is_read_by_the_kernel():
    # the kernel and its stages read the settings as ``p.<name>`` (p = _read_params(params))
    src = inspect.getsource(raycast).replace(inspect.getsource(CastParams), "")
    for name in CastParams._fields:
        assert re.search(rf"\bp\.{name}\b", src), f"{name} is packed but never read"
    assert src.count("params[") == inspect.getsource(_read_params.py_func).count("params[")
