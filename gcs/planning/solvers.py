"""Names of the job-ordering solvers (kept apart from tsp.py, which compiles numba
kernels on import, so the command line can offer them without that cost)."""

SOLVERS = ("auto", "ils", "thesis-ga", "held-karp")
DEFAULT_SOLVER = "auto"
