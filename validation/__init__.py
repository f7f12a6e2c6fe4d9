"""turboctl stage: validation."""
