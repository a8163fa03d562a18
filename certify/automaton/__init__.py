"""Simulation of the paper's switching automaton (DONE, STEER, DRIVE) on certified systems."""

from certify.automaton.plans import Plans
from certify.automaton.simulator import Options, Outcome, Runs, sample_starts, simulate
from certify.automaton.switching import Mode, Thresholds

__all__ = ["Mode", "Options", "Outcome", "Plans", "Runs", "Thresholds", "sample_starts", "simulate"]
