"""The paper's failure detector: clusters -> elements -> descriptors -> decision, and the experiments.

Contract: ``from detector import SceneDescriptors, RuleClassifier``.
"""

from slamfd.core.lazy import lazy_exports

__all__ = [
    "DESCRIPTOR_NAMES",
    "DetectorConfig",
    "RuleClassifier",
    "SceneAnalysis",
    "SceneDescriptors",
    "describe",
    "extract",
]

#: The public names are imported on first use (:mod:`slamfd.core.lazy`): ``import slamfd.cli`` (every
#: ``slamfd`` command) then does not load scikit-learn unless the command needs it.
lazy_exports(
    __name__,
    {
        "DetectorConfig": ".config",
        **dict.fromkeys(
            ("DESCRIPTOR_NAMES", "SceneAnalysis", "SceneDescriptors", "describe"), ".descriptors"
        ),
        "extract": ".descriptors",
        "RuleClassifier": ".rules",
    },
)
