// The API specifications (api/openapi.yaml, api/asyncapi.yaml) built into the binary, so that the
// server serves the ones it implements (/api/v1/openapi.yaml, /api/v1/asyncapi.yaml).
#pragma once

#include <string>

namespace graspd::server {

const std::string& openapi_yaml();
const std::string& asyncapi_yaml();

}  // namespace graspd::server
