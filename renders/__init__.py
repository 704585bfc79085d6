"""renders package (grows in later issues)."""
