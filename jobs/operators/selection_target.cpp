// The options of the steps that write a selection (jobs/operators/selection_target.h).
#include "jobs/operators/selection_target.h"

namespace hv {

std::vector<OptionSpec> selection_target_options(const std::string& name_help) {
  OptionSpec mode{"mode", OptionType::kString, "replace",
                  "replace, add, difference or intersection"};
  for (const auto& [name, m] : select_mode_names()) mode.choices.push_back(name);
  return {{"name", OptionType::kString, "", name_help, true}, mode};
}

SelectMode selection_mode(const JobStep& s) {
  SelectMode mode = SelectMode::kReplace;
  parse_select_mode(s.text("mode"), &mode);
  return mode;
}

}  // namespace hv
