"""Rail vehicles (seed 001; shared/spec/models-rail.md): the wheelset and its stability."""
