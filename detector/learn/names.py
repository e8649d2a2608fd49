"""The names of the decision methods, without the methods: what the ``slamfd`` command line offers as
choices and prints as table titles, importable without scikit-learn (:mod:`detector.learn.methods`
re-exports them and builds the methods)."""

#: The methods that learn, in the order of the paper's Table II (then ``hgb``).
LEARNERS: tuple[str, ...] = ("logistic", "mlp", "forest", "ensemble-mlp", "adaboost", "hgb")
#: Every method, the rules first, as the columns of Table II.
METHODS: tuple[str, ...] = ("rules", *LEARNERS)
#: The physics baselines (:mod:`detector.physics`): they read the physics descriptors, not the paper's 20.
BASELINES: tuple[str, ...] = ("observability", "degeneracy")
#: Display names, as in the paper's tables.
TITLES = {
    "rules": "Inference Rules",
    "logistic": "Logistic Regression",
    "mlp": "Multilayer perceptron",
    "forest": "Decision Forests",
    "ensemble-mlp": "Ensemble MLP",
    "adaboost": "Adaptive Boosting",
    "hgb": "Gradient Boosting",
    "observability": "Observability (CRB)",
    "degeneracy": "Degeneracy factor",
}
