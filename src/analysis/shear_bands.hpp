#pragma once
// Series I localisation (paper §4.1, Figs. displacements_250 and phase_plane_band): shear bands
// found in the strain profiles γ(x2) recorded at successive mean strains γ̄.
//
// Over a sliding window [γ̄a, γ̄b] the local increment relative to the mean is
//     r(x2) = (γ(x2, b) − γ(x2, a)) / (γ̄b − γ̄a),  γ̄ the slices' mean (1 where shear is uniform).
// A band of the window is a maximal run of slices, on the periodic x2 axis, with r > threshold;
// its position is the centroid of r − 1 over the run and its thickness the full width at half of
// its peak r (interpolated between slice centres), so that the thickness does not depend on the
// detection threshold. Bands of successive windows are joined into tracks by position (periodic
// distance up to match_distance from a track's last position; a track may go inactive and come
// back, as the paper's band C did). A track is persistent when it is active in the last window;
// `persistent_since` is where its last uninterrupted run of active windows began.

#include <vector>

namespace demlab::analysis {

/// γ(x2) per output row: gamma[row][slice], slices of equal height l2 / M centred at x2.
struct StrainProfiles {
    double l2 = 0.0;
    std::vector<double> x2;                  ///< slice centres, increasing, M of them
    std::vector<std::vector<double>> gamma;  ///< rows × M, relative to the reference state
    std::vector<double> mean_gamma;          ///< per row: the cell's γ̄ (e.g. /profiles/gamma)
};

struct BandOptions {
    double window = 0.002;        ///< width of a window in γ̄
    double step = 0.001;          ///< between window starts in γ̄
    double threshold = 2.0;       ///< r above which a slice belongs to a band
    double match_distance = 5.0;  ///< D50
};

struct Band {
    double position = 0.0;   ///< D50, in [0, l2)
    double thickness = 0.0;  ///< D50, full width at half of the peak r
    double peak_ratio = 0.0;
    double width_above = 0.0;  ///< D50 of the run above the threshold
    int track = -1;
};

struct BandWindow {
    double gamma_start = 0.0, gamma_end = 0.0;  ///< γ̄ of the rows used
    std::vector<double> ratio;                  ///< r per slice
    std::vector<Band> bands;
};

struct BandTrack {
    std::vector<int> windows;  ///< indices of the windows where it is active, increasing
    std::vector<double> positions, thicknesses;
    bool persistent = false;
    double first_active = 0.0;      ///< γ̄ at the start of its first active window
    double last_active = 0.0;       ///< γ̄ at the end of its last active window
    double persistent_since = 0.0;  ///< γ̄ (persistent tracks only)
};

struct BandAnalysis {
    std::vector<BandWindow> windows;
    std::vector<BandTrack> tracks;
};

/// Throws std::invalid_argument naming the field for ragged or empty profiles, non-increasing
/// mean strains, l2 <= 0, or options out of range (window, step, match_distance > 0,
/// threshold > 1).
BandAnalysis find_bands(const StrainProfiles& profiles, const BandOptions& options = {});

/// The bands of one increment profile r (slices of height l2 / r.size()).
std::vector<Band> bands_of(const std::vector<double>& ratio, double l2, double threshold);

/// The band as the paper measures it (§4.1, Fig. displacements_250b): in the cumulative shear
/// profile q(x2) = γ(x2)/γ̄ of the row at mean strain `at_gamma` (strains relative to the
/// undeformed assembly), the peak of q within `search` D50 (periodic) of `near`, and the full
/// width at half of its height above the cell's median q (interpolated between slice centres).
/// Old bands that are no longer active stay in q as residual humps beside it.
struct CumulativeBand {
    double gamma_mean = 0.0;  ///< γ̄ of the row used
    double position = 0.0;    ///< D50, the peak's slice centre
    double peak = 0.0;        ///< q at the peak
    double baseline = 0.0;    ///< median q
    double thickness = 0.0;   ///< D50
};

/// Throws std::invalid_argument as find_bands does for bad profiles, and naming `at_gamma` when
/// it is beyond the last row by more than 1 %, or `search` when it is not > 0.
CumulativeBand cumulative_band(const StrainProfiles& profiles, double at_gamma, double near,
                               double search);

/// One point of a phase-plane loop: strains relative to the reference row.
struct LoopPoint {
    double x2 = 0.0, dgamma = 0.0, dgamma_p = 0.0;
};

/// γ − γ_ref and its x2-derivative (periodic central differences) at the slices within
/// half_width of centre (periodic), in order of x2 across the band: the loop of Fig.
/// phase_plane_band for one row.
std::vector<LoopPoint> phase_loop(const StrainProfiles& profiles, std::size_t reference_row,
                                  std::size_t row, double centre, double half_width);

}  // namespace demlab::analysis
