"""Real 2D laser data: readers of real logs, and their import into the dataset schema of
:mod:`slamfd.core.dataset`.

Nothing here simulates. :mod:`realdata.carmen` reads CARMEN logs, :mod:`realdata.importer` writes them as
datasets (``slamfd import-carmen``), so that every dataset command works on real scans. This package may use
:mod:`simulator` and :mod:`scenes`, never :mod:`detector`.
"""
