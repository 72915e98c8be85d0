"""`wrnsga generate`."""
