"""The typer command-line interface: one module per command, thin, catching ShapecError only."""
