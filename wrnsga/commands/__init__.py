"""Sub-commands of `wrnsga`, one module each."""
