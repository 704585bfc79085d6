"""renders package."""
