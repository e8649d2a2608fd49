"""The paper's failure detector: clusters -> elements -> descriptors -> decision, and the experiments.

Contract: ``from detector import SceneDescriptors, RuleClassifier``.
"""

import importlib

#: The public names and their modules, imported on first use (PEP 562): ``import slamfd.cli`` (every
#: ``slamfd`` command) then does not load scikit-learn unless the command needs it.
_EXPORTS = {
    "DetectorConfig": ".config",
    "DESCRIPTOR_NAMES": ".descriptors",
    "SceneAnalysis": ".descriptors",
    "SceneDescriptors": ".descriptors",
    "describe": ".descriptors",
    "extract": ".descriptors",
    "RuleClassifier": ".rules",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'detector' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))


__all__ = [
    "DESCRIPTOR_NAMES",
    "DetectorConfig",
    "RuleClassifier",
    "SceneAnalysis",
    "SceneDescriptors",
    "describe",
    "extract",
]
