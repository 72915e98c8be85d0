"""`wrnsga coordinator`."""
