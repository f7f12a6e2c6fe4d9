"""turboctl stage: linearize."""
