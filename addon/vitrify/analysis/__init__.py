"""What is read from an element after it is made: the plane cut of its tetrahedra
(``plane_cut``), section images and their statistics (``sections``), the same
statistics of real images (``images``), model against reality (``compare``) and the
digital twin of a CT volume (``twin``)."""
