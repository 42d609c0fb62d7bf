#pragma once
// What the libFuzzer harnesses (tests/fuzz/libfuzzer, docs/reliability.md) share: a
// scratch folder of this process, and writing an input to a file in it.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace hv::fuzz {

inline const std::string& scratch() {
  static const std::string dir = [] {
    const std::string d =
        std::filesystem::temp_directory_path() / ("hv-libfuzzer-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string write_input(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch() + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace hv::fuzz
