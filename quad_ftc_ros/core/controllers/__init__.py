"""Control laws: the seam (``base``), the registry of names and plug-ins, the host and the
built-in laws (``ftsmc``, ``lqr``, ``aftsmc``)."""
