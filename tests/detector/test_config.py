"""DetectorConfig: validation names the key and value; dict and YAML round trips."""

from __future__ import annotations

import pytest

from detector.config import DetectorConfig
from slamfd.core.errors import InputError


def test_defaults_round_trip_dict_and_yaml():
    cfg = DetectorConfig(c=0.4, max_isolated=5)
    assert DetectorConfig.from_dict(cfg.to_dict()) == cfg
    assert DetectorConfig.from_yaml(cfg.to_yaml()) == cfg
    assert cfg.to_dict()["c"] == 0.4 and cfg.to_dict()["max_isolated"] == 5


@pytest.mark.parametrize(
    ("key", "value"),
    [("c", -1.0), ("sigma", 0.0), ("tau2", 1.5), ("max_isolated", 2.5), ("tau1", float("nan")), ("c", "big")],
)
def test_bad_value_names_key_and_value(key, value):
    with pytest.raises(InputError) as err:
        DetectorConfig(**{key: value})
    assert key in str(err.value) and repr(value) in str(err.value)


def test_unknown_key_is_rejected_with_valid_keys():
    with pytest.raises(InputError, match="tau3.*valid keys"):
        DetectorConfig.from_dict({"tau3": 1.0})


def test_config_is_frozen():
    with pytest.raises(AttributeError):
        DetectorConfig().c = 1.0  # type: ignore[misc]
