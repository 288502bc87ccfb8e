"""cli: the thin click layer over the stages (one module per command group)."""
