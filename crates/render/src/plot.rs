//! Line plots to PNG (plotters, bitmap backend, the committed DejaVu Sans font).
