"""Bond bridges and direct contacts between labelled grains (analysis.bond_contacts)
on synthetic volumes whose answer follows from their geometry."""

import numpy as np
import pytest

from vitrify.analysis import bond_contacts as bcm
from vitrify.io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE

R2 = 24      # squared sphere radius, voxels^2 (radius 4.9)
D = 4        # the outermost plane of a sphere along x lies D voxels from its centre; its cap
             # there is y^2 + z^2 <= R2 - D^2 = 8, the full 5 x 5 square |y|, |z| <= 2
SHAPE = (24, 24, 60)
CY = CZ = 12


def _disk_points(r2):
    """Lattice points (y, z) with y^2 + z^2 <= r2."""
    y, z = np.mgrid[-8:9, -8:9]
    return int((y * y + z * z <= r2).sum())


class Volume:
    def __init__(self, shape=SHAPE):
        self.phase = np.full(shape, REGION_PORE, np.uint8)
        self.labels = np.zeros(shape, np.int32)
        self.z, self.y, self.x = np.indices(shape)

    def sphere(self, label, cx, cy=CY, cz=CZ, r2=R2):
        m = (self.x - cx) ** 2 + (self.y - cy) ** 2 + (self.z - cz) ** 2 <= r2
        self.phase[m] = REGION_GRAIN
        self.labels[m] = label
        return m

    def cylinder_x(self, x0, x1, rho2, cy=CY, cz=CZ):
        """Bond in the cylinder (y - cy)^2 + (z - cz)^2 <= rho2 for x0 <= x <= x1, where
        no grain is."""
        m = ((self.y - cy) ** 2 + (self.z - cz) ** 2 <= rho2) & (self.x >= x0) & (self.x <= x1)
        m &= self.phase != REGION_GRAIN
        self.phase[m] = REGION_BOND
        return m

    def run(self, **kw):
        return bcm.bond_contacts(self.phase, self.labels, **kw)


def _pair(bc, i, j):
    hit = np.nonzero((bc.pairs[:, 0] == i) & (bc.pairs[:, 1] == j))[0]
    return (int(bc.neck_voxels[hit[0]]), int(bc.contact_faces[hit[0]])) if len(hit) else None


def _partners(bc, label):
    k = np.searchsorted(bc.inner, label)
    assert k < len(bc.inner) and bc.inner[k] == label, f"grain {label} is not an inner grain"
    return int(bc.partners[k])


def _brute_necks(phase, labels, i, j):
    """Neck voxels of (i, j) by the definition, voxel by voxel (the reference)."""
    n = 0
    for z, y, x in zip(*np.nonzero(phase == REGION_BOND)):
        around = labels[max(z - 1, 0):z + 2, max(y - 1, 0):y + 2, max(x - 1, 0):x + 2]
        n += bool((around == i).any() and (around == j).any())
    return n


def test_two_spheres_joined_by_a_bond_cylinder_have_one_bridge():
    v = Volume()
    # Poles at x = 24 (grain 1) and x = 26 (grain 2): a gap of one voxel plane, x = 25.
    v.sphere(1, 24 - D)
    v.sphere(2, 26 + D)
    # Bond cylinder y^2 + z^2 <= 13 from x = 20 to 30: in the gap plane it is that disk;
    # each of its voxels is within one voxel (Chebyshev) of a cap voxel in both pole
    # planes (the 5 x 5 caps, dilated by one, are the 7 x 7 square, which holds every disk
    # point with y^2 + z^2 < 16), and no other bond voxel touches both grains (the rest
    # lies beside one pole, two planes from the other grain). So the neck is exactly the
    # cylinder's cross-section.
    v.cylinder_x(20, 30, 13)
    bc = v.run()
    expected = _disk_points(13)
    assert expected == 45
    assert _pair(bc, 1, 2) == (expected, 0)
    assert _brute_necks(v.phase, v.labels, 1, 2) == expected
    assert len(bc.pairs) == 1 and bc.bridged.tolist() == [True]
    assert bc.inner.tolist() == [1, 2]
    assert bc.partners.tolist() == [1, 1]
    assert bc.partner_histogram() == {0: 0, 1: 2}


def test_neck_of_a_thinner_cylinder_is_its_cross_section():
    v = Volume()
    v.sphere(1, 24 - D)
    v.sphere(2, 26 + D)
    v.cylinder_x(20, 30, 5)
    bc = v.run()
    assert _pair(bc, 1, 2) == (_disk_points(5), 0) == (21, 0)


def test_three_in_a_row_bond_only_between_the_first_two():
    v = Volume(shape=(24, 24, 80))
    v.sphere(1, 24 - D)
    v.sphere(2, 26 + D)
    v.cylinder_x(20, 30, 13)
    # Grain 3 one pore plane away from grain 2 (poles at x = 36 and 38): close, but no bond.
    v.sphere(3, 38 + D)
    bc = v.run()
    assert _pair(bc, 1, 2) == (45, 0)
    assert _pair(bc, 2, 3) is None and _pair(bc, 1, 3) is None
    assert bc.inner.tolist() == [1, 2, 3]
    assert bc.partners.tolist() == [1, 1, 0]
    assert bc.partner_histogram() == {0: 1, 1: 2}


def test_touching_spheres_without_bond_are_a_contact_not_a_bridge():
    v = Volume()
    # Poles at x = 24 and x = 25: the two 5 x 5 caps face each other across 25 voxel
    # faces, and no other voxels of the two grains are face neighbours.
    v.sphere(1, 24 - D)
    v.sphere(2, 25 + D)
    bc = v.run()
    assert _pair(bc, 1, 2) == (0, 25)
    assert bc.partners.tolist() == [0, 0]
    assert bc.contact_partners.tolist() == [1, 1]
    s = bcm.summary(bc, 15.0)
    assert s["contact_pairs"] == 1 and s["bridged_pairs"] == 0
    assert s["contact_area_um2"]["median"] == pytest.approx(25 * 225.0)


def test_a_bond_speck_below_the_minimum_is_no_bridge():
    v = Volume()
    v.sphere(1, 24 - D)
    v.sphere(2, 26 + D)
    # Three bond voxels in the gap plane on the axis: a neck of 3 < 4 voxels.
    v.phase[CZ, CY - 1:CY + 2, 25] = REGION_BOND
    bc = v.run()
    assert _pair(bc, 1, 2) == (3, 0)
    assert bc.partners.tolist() == [0, 0]
    assert bc.bridged.tolist() == [False]
    # The same speck passes a minimum of 3.
    assert v.run(min_neck_voxels=3).partners.tolist() == [1, 1]


def test_a_grain_on_the_window_face_gets_no_partner_count_but_is_a_partner():
    v = Volume()
    v.sphere(1, 24 - D)
    v.sphere(2, 26 + D)
    v.cylinder_x(20, 30, 13)
    # Grain 3 cut by the z = 0 face, bonded to grain 2 through a column of bond.
    v.sphere(3, 30, cz=2, r2=16)
    v.phase[(v.labels == 0) & (v.x >= 29) & (v.x <= 31) & (v.y >= 11) & (v.y <= 13)
            & (v.z >= 6) & (v.z <= 8)] = REGION_BOND
    bc = v.run()
    assert (v.labels[0] == 3).any()
    assert bc.inner.tolist() == [1, 2]
    # The column's middle plane z = 7 (3 x 3 voxels) lies between grain 3's pole voxel (z = 6)
    # and grain 2's 5 x 5 cap (z = 8): 9 neck voxels.
    assert _pair(bc, 2, 3) == (9, 0)
    assert bc.partners.tolist() == [1, 2]


def test_reach_two_sees_a_bridge_across_a_three_voxel_gap():
    v = Volume()
    # Poles at x = 24 and 28: bond planes x = 25, 26, 27.
    v.sphere(1, 24 - D)
    v.sphere(2, 28 + D)
    v.cylinder_x(20, 32, 13)
    assert v.run().partners.tolist() == [0, 0]
    bc = v.run(reach=2)
    # With reach 2 the middle plane x = 26 lies within two voxels of both caps: its disk
    # y^2 + z^2 <= 13 again (the 5 x 5 caps, dilated by two, cover it); planes 25 and 27
    # lie three voxels from the far pole.
    assert _pair(bc, 1, 2) == (45, 0)
    assert bc.partners.tolist() == [1, 1]


def test_summary_reports_necks_in_um2_and_the_histogram():
    v = Volume(shape=(24, 24, 80))
    v.sphere(1, 24 - D)
    v.sphere(2, 26 + D)
    v.cylinder_x(20, 30, 13)
    v.sphere(3, 38 + D)
    s = bcm.summary(v.run(), 15.0)
    assert s["inner_grains"] == 3
    assert s["partners_histogram"] == {0: 1, 1: 2}
    assert s["partners_mean"] == pytest.approx(2 / 3)
    assert s["neck_area_um2"]["median"] == pytest.approx(45 * 225.0)
    assert s["bridged_pairs"] == 1 and s["inner_pairs"]["bridged"] == 1


@pytest.mark.parametrize("change, field", [
    (lambda p, l: (p[0], l[0]), "phase"),
    (lambda p, l: (p, l[:, :, :-1]), "labels"),
    (lambda p, l: (p, l.astype(float)), "labels"),
    (lambda p, l: (p, l - 1), "labels"),
    (lambda p, l: (np.where(p == REGION_PORE, 7, p).astype(np.uint8), l), "phase"),
    (lambda p, l: (np.where(l > 0, REGION_BOND, p).astype(np.uint8), l), "labels"),
])
def test_invalid_input_names_the_field(change, field):
    v = Volume()
    v.sphere(1, 24 - D)
    phase, labels = change(v.phase, v.labels)
    with pytest.raises(bcm.BondContactError, match=field):
        bcm.bond_contacts(phase, labels)


@pytest.mark.parametrize("kw, field", [({"min_neck_voxels": 0}, "min_neck_voxels"),
                                       ({"min_neck_voxels": 2.5}, "min_neck_voxels"),
                                       ({"reach": 0}, "reach"), ({"reach": 4}, "reach")])
def test_invalid_parameters_name_the_field(kw, field):
    v = Volume()
    v.sphere(1, 24 - D)
    with pytest.raises(bcm.BondContactError, match=field):
        v.run(**kw)
    with pytest.raises(bcm.BondContactError, match="voxel_um"):
        bcm.summary(v.run(), 0.0)
