#pragma once
// The paper's campaign analyses over any set of payloads (the service's
// GET /v1/campaigns/{id}/analysis and `demlab analyze campaign`): the measure_* functions of the
// reproduction, applied to whatever series the payloads hold, as one JSON document.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace demlab::reproduce {

struct NamedPayload {
    std::string name;  ///< how the caller refers to it (a job id, a file name)
    std::filesystem::path file;
};

/// Per series present: "series_i" (microbands from void cells, the persistent shear band),
/// "series_ii" (mean σ21/p0–γ curve, peak, strain at the peak, largest
/// dilation rate), "series_iii" (folded samples binned by γ''D50²/γ around each shape's ratio ×
/// |γ'D50/γ| in [0, 0.1, 0.4, ∞), their mean curves; the hardening slope when Series II is there
/// too; rotations, spins, the spread and correlation of local strengths, dilatancy against the
/// gradients), "series_iv" (Table 2 per γo). Estimates are {mean, se, n}. Strain grids run to the
/// smallest gamma_max of each series. A payload that cannot be read is listed under "skipped"
/// with the reason (naming it by `name` only), and the rest are analysed.
nlohmann::json analyse_payloads(const std::vector<NamedPayload>& payloads);

}  // namespace demlab::reproduce
