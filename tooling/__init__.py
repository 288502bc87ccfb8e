"""tooling stage."""
