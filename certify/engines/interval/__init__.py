"""Rigorous interval engine: outward-rounded numpy arithmetic, branch and bound, Krawczyk."""
