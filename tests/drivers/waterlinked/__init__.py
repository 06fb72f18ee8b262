"""Tests for drivers.waterlinked."""
