"""Helpers shared by the tests, one module per topic."""
