"""`wrnsga validate`."""
