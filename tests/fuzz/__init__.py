"""Fuzzing: hypothesis properties over every input surface (see docs/fuzzing.md)."""
