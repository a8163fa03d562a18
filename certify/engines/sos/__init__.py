"""Sum-of-squares engine: polynomial claims -> SDP (cvxpy + Clarabel) -> exact rational certificates."""
