"""MAVLink adapters: codec, mission protocol machines, links, transfer client, tlog files.

The only package that imports pymavlink.
"""
