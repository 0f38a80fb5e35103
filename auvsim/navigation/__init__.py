"""The navigation filter at run time (docs/navigation.md): :mod:`.replay` runs it over a recorded run."""
