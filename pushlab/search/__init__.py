"""Offline searches over pushes: max recoverable push per direction (paper V, Fig. 3a) and
the LIPM capturability limits it is compared against."""
