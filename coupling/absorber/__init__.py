"""The equipment as a dynamic vibration absorber: single-mode theory (``theory``: fixed
points, Den Hartog, the three-element closed form, numerical H∞) and its use on the vehicle
(``tuning``: mass ratios, per-mount values, full-vehicle tuning)."""
