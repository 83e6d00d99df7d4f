"""``limmt view``: a local server and a browser page to look through a corpus store: the clip table with its
filter, sort and selections (:mod:`limmt.view.api` answers, :mod:`limmt.view.server` serves them and the page's
assets, which ship in ``limmt/view/assets``)."""
