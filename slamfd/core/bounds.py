"""Sane ranges of physical quantities, shared by every reader of user input (scene files, family parameters,
sensor blocks, real logs). A value outside is refused with one line naming the bound, never simulated into
an absurd result (a speed of 1e300 m/s, coordinates of 1e300 m, timestamps of 1e300 s).

``docs/scene-file.md`` states each bound. They are wide enough for real data: UTM eastings and northings
(about 5e5 and 5e6 m) and Unix timestamps (about 1.8e9 s) are inside.
"""

from __future__ import annotations

#: The largest coordinate or length, metres, in absolute value (1e7: every UTM northing is below it).
MAX_COORDINATE = 1e7
#: The largest speed, m/s, of the vehicle or of a mobile object (150 m/s is 540 km/h).
MAX_SPEED = 150.0
#: The largest timestamp, seconds, in absolute value (1e10 s: Unix time until the year 2286).
MAX_TIME = 1e10
