"""``python -m flightplan_gis``: the ``flightplan`` command line."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
