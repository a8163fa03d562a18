"""Untrusted engines: sampling, interval branch and bound, sums of squares."""
