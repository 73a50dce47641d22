"""Tests of the transports (bodypad.transports)."""
