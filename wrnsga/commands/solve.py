"""`wrnsga solve`."""
