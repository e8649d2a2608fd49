"""Decision making (paper section IV-E): the rules and the learners, training, model files.

- :mod:`.methods`: the registry of methods, their pipelines, hyper-parameters and failure scores;
- :mod:`.data`: a dataset as a learning problem (descriptors, labels, environments, families);
- :mod:`.train`: fitting, and hyper-parameter choice by environment-grouped cross-validation;
- :mod:`.modelfile`: safe model files (skops) that carry the descriptor config and columns.
"""

from .data import LearningSet, load_learning_set
from .methods import LEARNERS, METHODS, TITLES, SignedLog1p, failure_score, make_estimator
from .modelfile import Model, ModelError, load_model, save_model
from .train import fit_method, group_folds, tune

__all__ = [
    "LEARNERS",
    "METHODS",
    "TITLES",
    "LearningSet",
    "Model",
    "ModelError",
    "SignedLog1p",
    "failure_score",
    "fit_method",
    "group_folds",
    "load_learning_set",
    "load_model",
    "make_estimator",
    "save_model",
    "tune",
]
