"""dog package (grows in later issues)."""
