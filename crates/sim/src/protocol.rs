//! Calibration protocols (turntable steps under the LCD source or the sky).
