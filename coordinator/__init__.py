"""Coordinator: mission publishing, front merging, stopping rule."""
