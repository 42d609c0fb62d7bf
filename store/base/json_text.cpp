// JSON text of string fields (store/base/json_text.h).
#include "store/base/json_text.h"

#include <nlohmann/json.hpp>

namespace hv {

std::string json_text(const std::vector<std::pair<std::string, std::string>>& fields) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [k, v] : fields) j[k] = v;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string json_quoted(const std::string& value) {
  return nlohmann::json(value).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace hv
