"""slamfd: the top of the project, above every package.

``slamfd.core`` holds the foundations that every package shares (errors, pose maths, the dataset format,
the label rule, the observability maths, clustering, progress, CLI argument types); ``slamfd.cli`` is the
``slamfd`` command's dispatcher. The layer order, lowest first, is::

    slamfd.core -> scenes -> slam -> simulator -> realdata -> detector -> slamfd.cli

A module imports only from its own layer or below (``tests/test_layers.py`` enforces it).
"""
