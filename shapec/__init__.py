"""shapec: a shape-DSL compiler and planner for modular-robot organism formation."""

__version__ = "0.1.0"
