"""The bundled datasets and their generator."""
