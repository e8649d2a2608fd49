"""Decision making (paper section IV-E): the rules and the learners, training, model files.

- :mod:`.methods`: the registry of methods, their pipelines, hyper-parameters and failure scores;
- :mod:`.data`: a dataset as a learning problem (descriptors, labels, environments, families);
- :mod:`.train`: fitting, and hyper-parameter choice by environment-grouped cross-validation;
- :mod:`.modelfile`: safe model files (skops) that carry the descriptor config and columns.

The public names are imported on first use (:mod:`slamfd.core.lazy`), so that the ``slamfd`` command line
reads the method names (:mod:`.names`) without loading scikit-learn.
"""

from slamfd.core.lazy import lazy_exports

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

lazy_exports(
    __name__,
    {
        **dict.fromkeys(("LEARNERS", "METHODS", "TITLES"), ".names"),
        **dict.fromkeys(("LearningSet", "load_learning_set"), ".data"),
        **dict.fromkeys(("SignedLog1p", "failure_score", "make_estimator"), ".methods"),
        **dict.fromkeys(("Model", "ModelError", "load_model", "save_model"), ".modelfile"),
        **dict.fromkeys(("fit_method", "group_folds", "tune"), ".train"),
    },
)
