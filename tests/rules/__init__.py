"""Profiles, validation and the rule engine."""
