"""File formats and writing files, without domain decisions: PLY (``ply``), VTK XML
unstructured grids (``vtu``), grain mesh files (``grain_files``), the flat arrays of an
element's grains (``element_arrays``), a run's output set (``outputs``) and the staging
that makes every output appear complete or not at all (``staging``)."""
