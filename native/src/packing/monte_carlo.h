// Monte Carlo compression of hard grains in a periodic cell (private to the packer;
// PackingMethod::MonteCarlo, docs/packing.md).
//
// The scheme follows the hard-particle Monte Carlo compressions of Haji-Akbari et al.
// (Nature 462, 773, 2009) and the adaptive shrinking cell of Torquato & Jiao (Nature
// 460, 876, 2009), restricted to isotropic shrinking of a cell of the box's shape:
//  1. Random start: each grain in a uniformly random orientation at a uniformly
//     random place of a periodic cell at a low fraction (random sequential addition).
//  2. Compression: sweeps of random translations and rotations of every grain
//     (steps adapted to about a third accepted), and every third sweep a shrink of
//     the cell (centres scaled with it, shapes not) small enough that no surfaces
//     cross; pairs it brings closer than min_gap move apart in the next sweeps, whose
//     moves never bring a grain within the gap of more neighbours (nor through one).
//     The step shrinks while many pairs are caught; pairs that stay caught make the
//     cell grow back a step. No wall and no fixed grain: every grain moves, so the
//     packing keeps no memory of the start. The result has no pair closer than min_gap.
//     Where this stalls below the target (it creeps near jamming), isobaric Monte
//     Carlo follows (volume moves at a reduced pressure raised step by step, as in
//     Haji-Akbari et al.'s compressions): the cell may also grow, which lets caged
//     grains rearrange, and every state keeps the gap.
//  3. Sweeps at the final fraction (relax_sweeps) to decorrelate.
//  4. The box is cut out of the periodic packing where its fraction is the target
//     (bisection between two offsets on either side); then grains that end within
//     min_gap of a box face plane are moved clear, and one grain crossing a face is
//     moved along its normal until the fraction meets the target to the tolerance.
// Moves are checked by the same exact gap tests as the paper's method (GJK for
// convex pairs, the triangle test of mesh_collision.h otherwise), against the
// nearest periodic image of each neighbour. Sequential with streams derived from
// (seed, sweep, grain), so the result does not depend on the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "vitrify/grains.h"
#include "vitrify/packing.h"
#include "vitrify/progress.h"

namespace vitrify {

Packing pack_monte_carlo(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                         const ProgressCallback& progress);

}  // namespace vitrify
