"""Linear analysis of hydromech models and recordings.

- linearise: A, B, C, D of an FMU (or System) at an operating point from its analytic Jacobian
  -> LinearModel (eigenfrequencies and damping, frequency responses, channel selection)
- frequency: frequency responses, Bode data and plots, loop margins, closed-loop bandwidth,
  loops of a plant and a controller
- frf: frequency response functions (H1, coherence) estimated from time signals

Frequencies are in Hz, magnitudes in dB, phases in degrees throughout.
"""
from .frequency import (Loop, Margins, bode, close_loop, closed_loop_bandwidth, db_phase,
                        freqresp, log_grid, loop_margins, loop_transfer, margins, plot_bode,
                        tf_response)
from .frf import FRF, estimate_frf
from .linearise import LinearModel, linearise

__all__ = ["linearise", "LinearModel", "freqresp", "tf_response", "db_phase", "bode",
           "plot_bode", "log_grid", "Margins", "margins", "loop_margins",
           "closed_loop_bandwidth", "Loop", "loop_transfer", "close_loop", "FRF",
           "estimate_frf"]
