"""The command line's parts: shared flags, run fields, handlers (``etzd.cli`` assembles them)."""
