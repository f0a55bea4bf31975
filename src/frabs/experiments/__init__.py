"""Experiments: the paper's tables and figures, campaigns."""
