#pragma once
// The example jobs of docs/examples, built into hv (jobs/CMakeLists.txt generates their
// text from those files, so the demo runs exactly what the docs show).

namespace hv::cli {

extern const char* const kSelectFigureJob;  // docs/examples/select-figure.toml
extern const char* const kFig10To12Job;     // docs/examples/fig10-12.toml

}  // namespace hv::cli
