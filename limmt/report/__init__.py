"""The report of a curated corpus (``limmt report``, the spec's ``report`` stage): :mod:`limmt.report.page` builds
it from :mod:`~limmt.report.gather` (what the stages left, read through their contracts), the sections of
:mod:`~limmt.report.sections`, :mod:`~limmt.report.selections` and :mod:`~limmt.report.clips` (the per-clip table),
the figures of :mod:`~limmt.report.figures` (kept between reports by :mod:`~limmt.report.cache`) and the HTML of
:mod:`~limmt.report.markup`; :mod:`~limmt.report.render` renders clips offscreen."""
