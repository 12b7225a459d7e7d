"""The size limits of the organism language, each checked where it can first be seen.

Sources are refused above ``MAX_SOURCE_BYTES`` before they are read; the parser counts
pieces, nodes and expression terms as it reduces them and refuses a literal with more
digits than any cap; expansion stops at the module cap. Every limit is a ``SourceError`` at
the place that crossed it, so no input holds the whole tree of a file that will be refused.
"""

from __future__ import annotations

from shapec.lattice import MAX_MODULES
from shapec.textfile import MAX_TEXT_BYTES

MAX_SOURCE_BYTES = MAX_TEXT_BYTES
#: Piece definitions in one file.
MAX_PIECES = 10_000
#: Modules, chains and piece uses written in one file: each stands for at least one module.
MAX_NODES = MAX_MODULES
#: Numbers and names in all the expressions of one file, piece parameters included.
MAX_TERMS = 100_000
#: Largest integer literal: more digits than any cap can use are refused before conversion.
MAX_NUMBER = 10**9
#: Largest magnitude of an intermediate value while an expression is evaluated.
MAX_VALUE = 10**18
