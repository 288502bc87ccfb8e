"""dfa stage."""
