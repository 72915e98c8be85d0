"""Island worker: the WRNSGA-II engine run behind Zenoh."""
