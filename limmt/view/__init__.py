"""``limmt view``: a local server and a browser page to look through a corpus store: the clip table with its
filter, sort and selections, and a 3D player of the chosen clip (:mod:`limmt.view.api` answers,
:mod:`limmt.view.scene` gives the player the robot's meshes and the clip's body poses, :mod:`limmt.view.server`
serves them and the page's assets, which ship in ``limmt/view/assets``)."""
