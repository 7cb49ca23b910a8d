//! Reading sample tables (`samples.csv` from `skypol simulate`, or real hardware logs) for the solver.
