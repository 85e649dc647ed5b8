"""Every composition in the grid is met or refused with its reason and the nearest
reachable bond fraction (solid bond model): each convex shape and 'mixed', at two
grain fractions the packing reaches, bond fractions 0.05 to 0.25 with at least 10 %
pores, on a small element (CT grains: test_ct_case.py; the paper's element at more
fractions: scripts/bond_grid.py and docs/bond.md)."""

import pytest

from vitrify.analysis import bond_grid
from vitrify.spec import default_spec

SHAPES = ("tetrahedron", "octahedron", "hexahedron", "icosahedron", "mixed")
GRAINS = (0.30, 0.45)
BONDS = (0.05, 0.15, 0.25)


def small_base() -> dict:
    s = default_spec()
    s["seed"] = 2
    s["element"]["size_um"] = 100.0
    s["grains"]["count"] = 40
    s["grains"]["size_um"] = 40.0
    s["packing"]["relax_sweeps"] = 10
    return s


def check(cells, tolerance):
    for c in cells:
        where = f"{c['shape']} grain {c['grain']} bond {c['bond']}"
        assert c["outcome"] in ("reached", "refused"), (where, c)
        if c["outcome"] == "reached":
            assert abs(c["reached"] - c["bond"]) < tolerance, where
        else:
            # The message says why and what is reachable instead, on the right side.
            assert c["nearest"] is not None, (where, c["message"])
            assert "bond.volume_fraction" in c["message"], where
            assert (c["nearest"] > c["bond"]) == (c["side"] == "floor"), where
            assert abs(c["nearest"] - c["bond"]) >= tolerance, where


@pytest.mark.parametrize("shape", SHAPES)
def test_grid_cells_are_met_or_refused_with_the_nearest_value(shape):
    base = small_base()
    cells = []
    for g in GRAINS:
        cells += bond_grid.row(base, shape, g, [b for b in BONDS if b <= 0.9 - g + 1e-12])
    assert len(cells) == 6
    check(cells, base["bond"]["tolerance"])
    # At the defaults the solid model meets every one of these realistic compositions.
    assert all(c["outcome"] == "reached" for c in cells), [c for c in cells if c["outcome"] != "reached"]


def test_refusal_names_the_nearest_reachable_fraction():
    msg = ("bond.volume_fraction: bond volume fraction 0.050 could not be reached: with the middle radius at 0.01 "
           "of the end circles the bond fraction is 0.0686; fewer bridges (bond.adjacency_factor) lower it")
    c = bond_grid.refusal(0.05, msg)
    assert c["nearest"] == 0.0686 and c["side"] == "floor"
    c = bond_grid.refusal(0.5, "... with the middle radius at 1.50 of the end circles the bond fraction is 0.4210.")
    assert c["nearest"] == 0.421 and c["side"] == "ceiling"
