"""evolution package (grows in later issues)."""
