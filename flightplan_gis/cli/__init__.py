"""The command line over the library: ``flightplan`` and its commands, one module each
(``plan``, ``compare``, ``options``, ``georef``, ``cameras``), their shared option groups in
``args`` and the parser and entry point in ``app``."""

from .app import main

__all__ = ["main"]
