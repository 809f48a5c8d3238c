"""Test support that ships with the product: the mock autopilot and link conformance checks.

Nothing outside ``testing/`` and ``tests/`` imports this package.
"""
