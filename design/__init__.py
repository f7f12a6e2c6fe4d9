"""turboctl stage: design."""
