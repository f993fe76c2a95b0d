// Closed-form initialisation (docs/method.md §3.3) of the §3.1 transforms against a robust
// cross-view consensus.
//
// 1. Per segment s, candidate k, channel c: the mean m[s,k,c] of the candidate over the segment.
// 2. Per object o, channel c: the consensus C[o,c] = lower median over every (segment of o,
//    candidate) of m[s,k,c]; the median ignores the minority of candidates whose per-object
//    colour/scale is off, and it pools all views, so it is one value per 3D object.
// 3. Per pixel target: the per-pixel median over the K candidates, moved so that its segment mean
//    is the consensus (albedo: multiplied by C / mean, keeping the pattern; roughness/metallic:
//    shifted by C − mean), clamped to the channel's range.
// 4. Per (s, k): ridge least squares of [A | t] (3x4) and (α, β) for roughness and metallic,
//      min Σ_p ‖T·[x_p; 1] − y_p‖² + λ·N_s·‖T − T_identity‖²,
//    solved by 4x4 / 2x2 Cholesky; λ (`ridge`) keeps the init near identity where the data is
//    weak (flat segments) — stage 4 regularises toward identity again (docs/method.md §3.2).
#pragma once
#include <vector>

#include "fusion/alignment.h"
#include "fusion/candidates.h"
#include "fusion/segments.h"

namespace iif {

// [S][K][5] segment means of each candidate (double precision sums, per-view parallel).
std::vector<double> segment_candidate_means(const Candidates& c, const Segments& s);

// [num_objects][5] consensus (object ids index rows; objects never seen are 0).
std::vector<double> object_consensus(const Segments& s, int K, const std::vector<double>& segment_means,
                                     int num_objects);

// Solves (M + λ I) w = b + λ w0 for symmetric positive definite M (n <= 4) by Cholesky, in place
// into w. Returns false (w = w0) when the system is not positive definite.
bool solve_ridge(int n, const double* M, const double* b, double lambda, const double* w0, double* w);

Alignment consensus_alignment(const Candidates& c, const Segments& s, double ridge);

}  // namespace iif
