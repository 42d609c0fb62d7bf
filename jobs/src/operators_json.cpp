// The operator registry as JSON (jobs/job.h: operators_json).
#include <nlohmann/json.hpp>

#include "jobs/job.h"

namespace hv {

std::string operators_json() {
  nlohmann::json all = nlohmann::json::array();
  for (const OperatorSpec& op : operator_registry()) {
    nlohmann::json options = nlohmann::json::array();
    for (const OptionSpec& o : op.options) {
      nlohmann::json opt = {{"name", o.name},
                            {"type", option_type_name(o.type)},
                            {"default", o.default_text},
                            {"required", o.required},
                            {"help", o.help}};
      if (o.vector_size) opt["size"] = o.vector_size;
      if (!o.choices.empty()) opt["choices"] = o.choices;
      options.push_back(opt);
    }
    all.push_back({{"name", op.name},
                   {"help", op.help},
                   {"writes_store", operator_writes_store(op.name)},
                   {"options", options}});
  }
  return all.dump(2);
}

}  // namespace hv
