//! Table 1 and Figures 5-6 of the paper (angle computation).
