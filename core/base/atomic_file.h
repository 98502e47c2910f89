// Saving a file atomically: the text is written to "<path>.tmp", which then replaces `path` in one
// rename, so a reader sees the old file or the new one, never half of one.
#pragma once

#include <string>

namespace delta {

// Empty on success; else "cannot write <path>.tmp: <why>" or "cannot replace <path>: <why>", and
// `path` is as it was (the temporary file is removed).
std::string saveFileAtomically(const std::string& path, const std::string& text);

} // namespace delta
