"""The paper's failure detector: clusters -> elements -> descriptors -> decision, and the experiments.

Contract (DESIGN.md section 7): ``from detector import SceneDescriptors, RuleClassifier``.
"""

from .config import DetectorConfig
from .descriptors import DESCRIPTOR_NAMES, SceneAnalysis, SceneDescriptors, describe, extract
from .rules import RuleClassifier

__all__ = [
    "DESCRIPTOR_NAMES",
    "DetectorConfig",
    "RuleClassifier",
    "SceneAnalysis",
    "SceneDescriptors",
    "describe",
    "extract",
]
