"""The A* formers: the thesis' joint A* (``joint``) and the ``scalable`` unlabelled planner.

``problem`` defines the grid formation problem and the result type, ``validate`` checks any
plan independently, ``measures`` measures plans, ``draw`` prints them as ASCII.
"""
