"""The DAM former: one state machine per robot (``controller``, ``brain``) in a physics world.

The loop (``harness``) owns the world and the rooms around it: arena and starts, sensors,
message channels, docking, wheels, metrics; ``former`` puts it behind the Former protocol and
``validate`` checks a run independently. The model and its calibration: docs/dam.md.
"""
