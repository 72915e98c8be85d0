"""`wrnsga evaluate`."""
