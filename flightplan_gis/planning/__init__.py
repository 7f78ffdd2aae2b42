"""The planner's stages, one module each, in the order the pipeline runs them.

- :mod:`.figures`: the height, the footprint's figures, the speed, and the promise the layout keeps;
- :mod:`.azimuth`: the strips' azimuth, by the flight time of exact layouts;
- :mod:`.sequence`: the stations in flight order;
- :mod:`.altitudes`: heights over flat ground or a DEM;
- :mod:`.route`: transits, batteries, lengths and times;
- :mod:`.coverage`: the promise counted on a raster;
- :mod:`.pipeline`: ``plan_survey``, the stages in order (the strips are :mod:`..layout`'s, the
  staggered ends :mod:`..prune`'s, a corridor's bends :mod:`..joints`', the ground fit
  :mod:`..ground_fit`'s).
"""
