"""The CARMEN laser record types, without the reader: what ``slamfd import-carmen --record`` offers,
importable without numpy (:mod:`realdata.carmen` re-exports them and reads the logs)."""

#: Old-format laser records (front, rear).
OLD_TYPES = ("FLASER", "RLASER")
#: New-format laser records with poses (front, rear).
ROBOT_TYPES = ("ROBOTLASER1", "ROBOTLASER2")
#: New-format laser records without a pose.
RAW_TYPES = ("RAWLASER1", "RAWLASER2", "RAWLASER3", "RAWLASER4")
#: Every laser record type read.
RECORD_TYPES = OLD_TYPES + ROBOT_TYPES + RAW_TYPES
