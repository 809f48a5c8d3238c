"""Geometry and planning in local metres (core layer).

Imports only the standard library, numpy and ``quicknav_mav.errors``; pyproj only in
``geo/frame.py``. Never the mission model, pymavlink or any I/O.
"""
