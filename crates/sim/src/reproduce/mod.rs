//! Reproductions of the tables and figures of Xian et al. (2014), Sensors 14(9):17068.

pub mod calib_paper;
pub mod solver_paper;
