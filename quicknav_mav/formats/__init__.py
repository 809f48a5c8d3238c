"""File adapters: QGC .plan, QGC WPL 110, fence/rally files, obstacle YAML, GeoJSON.

``parse_*``/``dump_*`` work on text and are pure; ``read_*``/``write_*`` in ``files.py`` own the
path and the atomic write.
"""
