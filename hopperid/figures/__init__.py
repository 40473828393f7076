"""The report: report.md and its figures, drawn from plain data with matplotlib's Agg canvas
(no pyplot).

- :mod:`hopperid.figures.report`: which figures a run's test draws, and where; the text of
  report.md and of campaign_report.md, from the results document and arrays.

- :mod:`hopperid.figures.plots`: FRFs (dB re 1 (m/s^2)/N, coherent phase, coherence; the
  featured channels and every channel as small multiples, ticked on the outer panels only),
  the stabilization diagram over the summed FRF, the resonance margins, the update's
  coverage of the truth.
- :mod:`hopperid.figures.shapes`: mode shapes as wireframes of the hopper and the rod
  (orthographic projections of the 3D rig on one plain axes), model and measured side by
  side.
- :mod:`hopperid.figures.operational`: an output-only test's SSI stabilization diagram with
  the machine's harmonics apart.

It imports only the model; matplotlib is loaded when a figure module is imported, so
import the module you draw with (``from hopperid.figures import plots``). The pipeline
hands its settings to the report as a :class:`~hopperid.figures.report.ReportOptions`
(:mod:`hopperid.pipeline.report`).
"""
