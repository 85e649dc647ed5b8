// Stage 2: arranging the grains (paper, section 2).
//  1. Hexagonal close packing of equal spheres of the largest bounding-sphere
//     radius (src/packing/lattice.h), random grain orientations (Fig. 3).
//  2. Too much grain in the box: the lattice is scaled up until the prescribed
//     fraction is met exactly. Too little: compaction by collision-free translations
//     toward the box centre or a plane through it, combined with rotations (Fig. 4).
//  3. Relaxation: random moves of the grains inside the box, with the grains cut
//     by the six box planes fixed, to even out the compaction's density gradient.
// Every accepted configuration keeps all grain pairs at least `min_gap` apart.
//
// PackingMethod::MonteCarlo instead compresses the grains as hard particles in a
// periodic cell without walls (src/packing/monte_carlo.h, docs/packing.md) and cuts
// the element's box out of the periodic packing; grains that reach into the box more
// than once (across the cell's faces) appear once per image (Packing::image_of).
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "vitrify/errors.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/grains.h"
#include "vitrify/progress.h"

namespace vitrify {

enum class CompactionTarget { Center, Plane };
enum class PackingMethod { Paper, MonteCarlo };

struct PackingParams {
  PackingMethod method = PackingMethod::Paper;
  Aabb box{{0, 0, 0}, {160, 160, 160}};  // the structure element, micrometres
  double volume_fraction = 0.40;         // grain volume fraction inside the box
  CompactionTarget compact_toward = CompactionTarget::Center;
  int plane_axis = 2;                    // Plane mode: normal axis of the plane through the box centre
  bool rotations = true;                 // combine compaction moves with rotations
  bool relax = true;
  int relax_sweeps = 100;                // relaxation passes over the inner grains (Monte Carlo:
                                         // sweeps at the final density, after the compression)
  double min_gap = 1.0;                  // minimum surface distance between grains, micrometres
  int max_sweeps = 4000;                 // compaction stops after this many sweeps at the latest
  double fraction_tolerance = 1e-9;      // how closely the scaling/compaction meets the target
  // Monte Carlo only: the periodic cell is the box itself. The grains must fill
  // volume_fraction of it (grains_filling); no box cut, and every grain that crosses a
  // face reaches in again across the opposite one as an image (Packing::image_of).
  bool periodic = false;
  // Monte Carlo only: contacts. With stickiness > 0 the sweeps at the final fraction
  // (relax_sweeps) attract grains that come within min_gap + contact_range of each
  // other: a move that changes a grain's such contacts by dN is kept with probability
  // min(1, exp(stickiness dN)) (sticky hard particles). 0: hard grains only.
  double stickiness = 0.0;
  // Monte Carlo only: contacts by removal. The grains are compressed until they jam,
  // then the grains with the fewest contacts for their surface are taken out until the
  // cell holds the target fraction: a skeleton of grains held near the gap by their
  // neighbours, the removed grains' room pores. Only sticky sweeps follow (hard ones
  // would loosen the contacts).
  bool contacts_by_removal = false;
  double contact_range = 1.0;            // micrometres beyond min_gap
};

struct PackingStats {
  double lattice_radius = 0.0;     // sphere radius of the close packing (r_bs,max + gap/2)
  double lattice_scale = 1.0;      // > 1 when the lattice was scaled up
  double initial_fraction = 0.0;   // grain fraction in the box of the initial lattice
  double fraction = 0.0;           // final grain fraction in the box
  int compaction_sweeps = 0;
  long long compaction_moves_tried = 0, compaction_moves_accepted = 0;
  int relax_sweeps = 0;
  int relaxed_grains = 0;          // inner grains that relaxation may move
  long long relax_moves_tried = 0, relax_moves_accepted = 0;
  // Grain fraction per octant (index = x + 2y + 4z bits), after relaxation and before.
  std::array<double, 8> octant_grain_fractions{}, octant_grain_fractions_before_relaxation{};
  // Grain fraction in the central box of half the edge (1/8 of the volume): shows
  // the radial density gradient compaction toward the centre leaves, which the
  // octants (all touching the centre) cannot.
  double core_grain_fraction_before_relaxation = 0.0, core_grain_fraction = 0.0;
  // Grains that end within min_gap of a box face plane (either side). Compaction and
  // relaxation never create such a state; only an initial or scaled lattice can
  // leave some (docs/packing.md).
  int face_clearance_violations = 0;
  double lattice_seconds = 0, compaction_seconds = 0, relaxation_seconds = 0;
  // Monte Carlo: the periodic cell at the end (a multiple of the box's shape), the
  // fraction the random start had in it, shrink steps tried and taken, where the box
  // was cut from the cell, and the moves that cleared the box faces and met the
  // fraction exactly after the cut.
  Vec3 cell_size{};
  double start_fraction = 0.0;
  long long shrinks_tried = 0, shrinks_accepted = 0;
  Vec3 box_offset{};
  int images = 0;
  long long cut_moves_tried = 0, cut_moves_accepted = 0;
  // Monte Carlo: the isobaric sweeps (after the shrinking compression stalled, and
  // always with contacts by removal; 0 without them), each with one volume move, the
  // volume moves kept, and the reduced pressure beta P <v> at the end of them.
  int pressure_sweeps = 0;
  long long volume_moves_accepted = 0;
  double final_pressure = 0.0;
  // Monte Carlo: the mean number of grains within min_gap + contact_range of a grain
  // after the sweeps at the final fraction (before the box cut).
  double mean_contacts = 0.0;
  // Contacts by removal: the fraction the grains jammed at, and the grains taken out.
  double jammed_fraction = 0.0;
  int removed_grains = 0;
};

struct Packing {
  // Per grain: world = rotation * local + translation. Monte Carlo: then one pose per
  // further image of a grain in the box, image k of grain image_of[k].
  std::vector<Pose> poses;
  std::vector<std::int32_t> image_of;
  PackingStats stats;
};

// The first grains (in order) whose volumes sum closest to `volume`, all scaled by
// one factor (1 within half a grain's share) so that they sum to it exactly: what a
// periodic cell of that grain volume holds. Throws std::invalid_argument when all
// the grains together hold less than `volume` less half the last grain's.
std::vector<Grain> grains_filling(const std::vector<Grain>& grains, double volume);
// Whether grains_filling can fill `volume` from these grains, and how many of them
// it takes (the count a periodic element needs); 0 when they hold too little.
std::size_t grains_filling_count(const std::vector<Grain>& grains, double volume);

// A periodic packing of the box from one pose per grain: each grain moved by whole
// boxes so that its bounding-sphere centre lies in the box, then one image (pose and
// image_of entry) per further shift by whole boxes that reaches into the box. What
// PackingParams::periodic returns (its stats aside); also for moving a periodic
// packing through its cell.
Packing periodic_images(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box);

// The grains with a copy per image (Packing::image_of), in the order of
// packing.poses; copy k gets id (largest id + 1 + k). The grains themselves when
// there are no images.
std::vector<Grain> with_images(const std::vector<Grain>& grains, const Packing& packing);

// Grain volume fraction per octant of the box (index = ix + 2 iy + 4 iz).
std::array<double, 8> octant_fractions(const std::vector<Grain>& grains, const std::vector<Pose>& poses,
                                       const Aabb& box);

// Grain volume fraction inside the box, exact from the clipped meshes.
double box_fraction(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box);

// Runs lattice, scaling or compaction, and relaxation. Throws UnreachableTarget if
// the target cannot be met, Cancelled if the progress callback asks to stop.
Packing pack_grains(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                    const ProgressCallback& progress = {});

}  // namespace vitrify
