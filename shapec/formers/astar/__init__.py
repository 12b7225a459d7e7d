"""The A* formers: the thesis' joint A* (``joint``), the ``scalable`` anonymous planner (``flow``
with TSWAP as the fallback) and the labelled planners (``lacam`` over ``pibt``).

``problem`` defines the grid formation problem and the result type, ``bounds`` the lower
bounds, ``validate`` checks any plan independently, ``measures`` measures plans, ``draw``
prints them as ASCII.
"""
