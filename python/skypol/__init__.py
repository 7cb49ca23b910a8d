"""skypol: skylight-polarization navigation sensors, from Python (numpy in and out).

The same crates as the ``skypol`` command line, through PyO3: every function calls the library
functions the CLI verb of the same name calls, so results agree with the CLI's files (tested to
1e-12; sky Stokes to the float32 precision that ``sky.exr`` stores). Arrays are float64 (codes and flags integers); shapes are in each docstring and in the
type stubs (``skypol/_skypol.pyi``). Bad input raises ``ValueError`` with the CLI's message (the
argument named where the CLI names a flag); a calibration that does not converge raises
``CalibrationError``. Long calls release the GIL and stop on Ctrl-C (``KeyboardInterrupt``).

    import numpy as np
    import skypol
    sc = skypol.Scenario.default()
    sky = skypol.Sky(sc)
    maps = sky.render(256)                      # dict of (256, 256) arrays S0, S1, S2, DoP, AoP
    cols = skypol.simulate(sc)                  # dict of samples.csv columns
    volts = np.column_stack([cols["v1_v"], cols["v2_v"], cols["v3_v"]])
    sol = skypol.solve(volts, method="ls")      # phi_rad, d, residual_v, condition, flags
"""

from ._skypol import (
    CalibrationError,
    Calibration,
    Scenario,
    Sky,
    __version__,
    calibrate,
    heading,
    run,
    simulate,
    solve,
    solve_flag_names,
)

#: Bits of the solver's ``flags`` (docs/ERRORS.md, "Solver flags").
SOLVE_FLAGS = {
    "singular": 1,
    "ill_conditioned": 2,
    "low_degree": 4,
    "degree_above_one": 8,
    "nonfinite_input": 16,
    "residual_overflow": 32,
}


def volts_of(columns, n_units=None):
    """The (N, U) voltage array of a ``simulate`` result (columns ``v1_v .. vU_v``)."""
    import numpy as np

    if n_units is None:
        n_units = sum(1 for k in columns if k.startswith("v") and k.endswith("_v") and k[1:-2].isdigit())
    return np.column_stack([np.asarray(columns[f"v{i}_v"], dtype=np.float64) for i in range(1, n_units + 1)])


__all__ = [
    "CalibrationError",
    "Calibration",
    "Scenario",
    "Sky",
    "SOLVE_FLAGS",
    "__version__",
    "calibrate",
    "heading",
    "run",
    "simulate",
    "solve",
    "solve_flag_names",
    "volts_of",
]
