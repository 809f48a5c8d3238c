"""The mission rewriter (use case layer): missions and obstacles in, rewritten missions out.

Imports ``mission`` and ``geo`` (and ``errors``); never ``formats``, ``mavlink``, the CLI, or
any I/O. One module per step (``engine`` runs them); the public API is ``quicknav_mav.rewrite``.
"""
