"""Obligation families: one module each; `registry.OBLIGATIONS` lists the fourteen ids."""

from certify.obligations.registry import IDS, OBLIGATIONS, Obligation

__all__ = ["IDS", "OBLIGATIONS", "Obligation"]
