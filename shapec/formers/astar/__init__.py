"""The A* formers: the thesis' joint A* (``joint``), the ``scalable`` anonymous planner (``flow``
with TSWAP as the fallback) and the labelled planners (``lacam``: LaCAM* over ``pibt``, refined
by ``lns``).

``problem`` defines the grid formation problem and the result type, ``distances`` the
labelled planners' compact distance rows, ``kernels`` their compiled (numba) steps, ``bounds``
the lower bounds, ``validate`` checks any plan independently, ``measures`` measures plans,
``draw`` prints them as ASCII.
"""
