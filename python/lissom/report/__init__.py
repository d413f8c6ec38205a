"""Reports of a simulated hand-over: PNG plots, the MP4 video, ``report.html``, a progress bar.

* :mod:`lissom.report.plots` -- joint motion with limits, supervisor timeline, target, distance.
* :mod:`lissom.report.video` -- offscreen MuJoCo rendering to MP4.
* :mod:`lissom.report.html` -- the one-page report with the comparison table.
* :mod:`lissom.report.progress` -- a dependency-free text progress bar.
"""
