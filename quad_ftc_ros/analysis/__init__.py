"""Metrics and figures computed from runs and bags."""
