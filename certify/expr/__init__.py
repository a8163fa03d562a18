"""The expression language: a whitelisted parser into sympy, and a small SSA program
that every numeric backend (float, interval, arb) executes."""
