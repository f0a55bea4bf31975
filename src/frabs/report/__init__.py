"""The HTML report of ``frabs reproduce``."""
