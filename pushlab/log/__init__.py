"""Offline loggers: a finished trial to MCAP (Foxglove) and to a Rerun ``.rrd``."""
