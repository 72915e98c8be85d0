"""Pure mission planning core: mission data, geometry, routes, fitness, encoding, wire codecs.

Nothing here imports zenoh or typer (CONVENTIONS.md, Architecture).
"""
