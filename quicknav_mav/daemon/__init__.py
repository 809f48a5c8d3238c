"""The companion-computer daemon (edge layer): watch, rewrite, upload, verify."""
