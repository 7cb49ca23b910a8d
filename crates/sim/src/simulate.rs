//! Running the sensor over a scenario: samples in parallel, rows streamed in order.
