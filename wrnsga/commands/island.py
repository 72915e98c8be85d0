"""`wrnsga island`."""
