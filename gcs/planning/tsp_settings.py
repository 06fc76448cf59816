"""Settings of the ILS that both its kernels (`tsp_kernels`, compiled) and its
driver (`tsp`, which must not import numba on a cold start) read."""

# Nodes from which, with one job class, the local search adds the Lin-Kernighan move
# (`tsp_kernels._try_lk_deep`) and `tsp.default_iterations` gives fewer, dearer kicks;
# below it the ILS without the move already finds LKH's tours (N = 100, gcs bench tsp).
LK_DEEP_MIN_NODES = 150

# Nodes from which, with one job class and a closed tour, the local search takes the
# Lin-Kernighan step on sequential 3-opt moves (`tsp_kernels._try_lk3_deep`) on
# alpha-nearness candidates, and `tsp.default_iterations` gives a ninth of the kicks
# (each about 4.5 times as dear; the first local optimum 1.5 % shorter at N = 1000).
# At equal time against the chain of 2-opt steps and fast_tsp (issue 15): N = 200, 80
# instances x 2 seeds, above the best seen 0.0181 -> 0.0104 % (fast_tsp 0.0103 %); N = 1000,
# 17 x 2: 0.110 -> 0.058 % (fast_tsp 0.046 %). N = 100 (below LK_DEEP_MIN_NODES, 50 x 3):
# 0.0031 % above the best seen in 54 ms before, 0.0001 % in 27 ms (fast_tsp at that time
# 0.0000 %); N = 50 and 30: the same tours' quality (optimal) in the same or less time
LK3_STEP_MIN_NODES = 50

# Nodes from which a closed tour of one class takes `tsp_kernels.WIDE_ALPHA_CANDIDATES`
# alpha-nearness candidates per node, where smaller tours (and every penalised solve: see
# there) take `tsp_kernels.ALPHA_CANDIDATES`, and `tsp.default_iterations` WIDE_KICK_SHARE
# of the kicks, for the same time (each kick about 1.19 times as dear). N = 1000, 27
# instances x 2 seeds (issue 15): above the best seen 0.0430 -> 0.0262 %, against fast_tsp
# at each run's own time +0.0249 -> +0.0124 % (better in 23 -> 25 of 54), median 651 -> 629 ms;
# with six candidates in the first local search 0.0425 against 0.0309 % above the best seen;
# 8 candidates did worse (0.051 against 0.024 %), so did LK3 depths 16 and 25
WIDE_CANDIDATES_MIN_NODES = 500
WIDE_KICK_SHARE = 0.84


def uses_wide_candidates(nodes, penalised):
    """Whether an ILS of `nodes` nodes takes the wider alpha lists and WIDE_KICK_SHARE of
    the kicks: from WIDE_CANDIDATES_MIN_NODES, never in a penalised solve. Plain Python:
    `tsp.default_iterations` calls it, `tsp_kernels._alpha_width` compiles it in."""
    return nodes >= WIDE_CANDIDATES_MIN_NODES and not penalised
