"""The report's figures, drawn from plain data with matplotlib's Agg canvas (no pyplot).

- :mod:`hopperid.figures.plots`: FRFs (dB re 1 (m/s^2)/N, coherent phase, coherence; the
  featured channels and every channel as small multiples), the stabilization diagram over
  the summed FRF, the resonance margins, the update's coverage of the truth.
- :mod:`hopperid.figures.shapes`: mode shapes as 3D wireframes of the hopper and the rod,
  model and measured side by side.

It imports only the model; matplotlib is loaded when a figure module is imported, so
import the module you draw with (``from hopperid.figures import plots``). Which figures a
run draws, and where, is the pipeline's report (:mod:`hopperid.pipeline.report`).
"""
