#pragma once
// Putting a finished output file in place so that a power cut leaves either no file or
// the whole file, never a torn one: the temporary is fsynced, renamed over the final
// name, and the folder fsynced. A journal line written after this names a file that is
// really there (docs/format/job.md, "Resume"). Writers encode into memory and publish
// the bytes, so every write error (a full disk) is seen: libraries writing to a path
// themselves can lose one (libpng through OIIO left a torn PNG on a full tmpfs).
#include <string>
#include <string_view>

#include "store/base/status.h"

namespace hv {

class Env;

// tmp -> path durably through env (null: the POSIX Env); on failure tmp is removed and
// path is untouched.
Status publish_output(const std::string& tmp, const std::string& path, Env* env = nullptr);

// bytes -> path durably through env (null: the POSIX Env), via path + ".tmp".
Status publish_bytes(const std::string& path, std::string_view bytes, Env* env = nullptr);

}  // namespace hv
