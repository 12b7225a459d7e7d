"""The simulator of DAM runs: pymunk world, sensing helpers and the OMPL approach planner.

Import the submodules directly (``shapec.sim.world``, ``shapec.sim.sensing``,
``shapec.sim.approach``): this package file stays empty so that importing one part does not pull
in pymunk, scipy and OMPL all at once.
"""
