"""dog package."""
