"""Foundations shared by every slamfd package; they import no other slamfd package.

- :mod:`slamfd.core.errors`: the error and warning types, and the message helpers.
- :mod:`slamfd.core.poses`: SE(2) pose maths, one angle convention (yaw wrapped to (-pi, pi]).
- :mod:`slamfd.core.dataset`: the HDF5 dataset format (writer, shards, reader, descriptor storage).
- :mod:`slamfd.core.labelrule`: the label rule (thresholds on the label signals) as data.
- :mod:`slamfd.core.observability`: the Fisher information and Cramér-Rao bound of a scan, with true or
  estimated normals.
- :mod:`slamfd.core.clustering`: connected components over the eq. 1 window (the detector's clustering,
  also used to estimate normals on real scans).
- :mod:`slamfd.core.progress`, :mod:`slamfd.core.cliargs`: progress display and CLI argument types.
- :mod:`slamfd.core.lazy`: package exports imported on first use, so that the command line and the pytest
  plugin start without numba, scikit-learn or matplotlib.
"""
