"""The paper's evaluation (section V): tables, figures, experiments 1 and 2, ablation and the quickstart.

- :mod:`.evaluate`: train every method, decide test sets, Tables I to III, ROC AUC, per-family rates;
- :mod:`.paper`: experiments 1 and 2 on the factory's presets;
"""
