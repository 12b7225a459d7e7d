"""The compiler: AST -> Organism IR -> lowerings (DAM plans, symbol sequence, goal cluster)."""
