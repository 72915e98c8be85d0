"""The `wrnsga` command line."""
