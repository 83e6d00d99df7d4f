"""The report of a curated corpus (``limmt report``, the spec's ``report`` stage): :mod:`limmt.report.page` builds
it from :mod:`~limmt.report.gather` (what the stages left, read through their contracts), the sections of
:mod:`~limmt.report.sections` and :mod:`~limmt.report.selections`, the figures of :mod:`~limmt.report.figures` and
the HTML of :mod:`~limmt.report.markup`; :mod:`~limmt.report.render` renders clips offscreen."""
