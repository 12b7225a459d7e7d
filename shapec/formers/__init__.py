"""The formers: planners that turn a compiled organism into a formation (DAM, A*)."""
