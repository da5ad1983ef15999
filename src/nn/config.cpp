// SPDX-License-Identifier: MIT
// The networks' configurations (nn/model.h): names and checks, Torch-free.
#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/nn/model.h"

namespace csipos::nn {

std::string to_string(output_kind kind) { return kind == output_kind::probmap ? "probmap" : "coords"; }

output_kind output_kind_from_string(const std::string& name) {
  if (name == "probmap") return output_kind::probmap;
  if (name == "coords") return output_kind::coords;
  raise("unknown output '{}'; must be probmap or coords", name);
}

void validate(const network_config& c) {
  field_validator v("network_config");
  visit_fields(v, c);
}

void validate(const training_config& c) {
  field_validator v("training_config");
  visit_fields(v, c);
}

}  // namespace csipos::nn
