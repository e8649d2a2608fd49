"""The CARMEN laser record types and odometry modes, without the reader: what ``slamfd import-carmen``
offers as ``--record`` and ``--odometry``, importable without numpy (:mod:`realdata.carmen` re-exports them
and reads the logs)."""

#: Old-format laser records (front, rear).
OLD_TYPES = ("FLASER", "RLASER")
#: New-format laser records with poses (front, rear).
ROBOT_TYPES = ("ROBOTLASER1", "ROBOTLASER2")
#: New-format laser records without a pose.
RAW_TYPES = ("RAWLASER1", "RAWLASER2", "RAWLASER3", "RAWLASER4")
#: Every laser record type read.
RECORD_TYPES = OLD_TYPES + ROBOT_TYPES + RAW_TYPES
#: The odometry readings of a CARMEN log (:meth:`realdata.carmen.CarmenLog.odometry`): ``auto`` takes the
#: first of them, in this order, whose median step agrees with the corrected poses'
#: (:data:`realdata.carmen.STEP_AGREEMENT`).
ODOMETRY_READINGS = ("chained", "interpolate", "preceding-chained", "preceding", "record")
#: Where :meth:`realdata.carmen.CarmenLog.odometry` takes the odometry from.
ODOMETRY_MODES = ("auto", *ODOMETRY_READINGS)
