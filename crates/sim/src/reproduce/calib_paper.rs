//! Tables 2-3 and Figures 7-8 of the paper (calibration).
