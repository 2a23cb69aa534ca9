#pragma once
// The HTTP form of a job (GET /v1/jobs/{id}, the listing's items, a cancel's answer), as
// proto/openapi.yaml's Job schema documents it.

#include <nlohmann/json.hpp>

#include "catalog/types.hpp"

namespace demlab::server::api {

nlohmann::json job_to_json(const catalog::JobRow& j);

}  // namespace demlab::server::api
