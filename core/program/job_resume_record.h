// The resume record of a job in progress as JSON (what `deltactl run` keeps on disk so that a run cut off resumes
// exactly): its fields read strictly by core's JSON reader, every problem an Error naming the field and why. The
// file itself (where, when, written atomically) is device/job_resume's.
#pragma once

#include "core/base/error.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace delta {

struct JobResumeFields {
    std::string file;                         // the job file's absolute path when it ran (shown, not trusted)
    std::string sha256;                       // hex of the file's bytes: the key
    std::uint16_t tag = 0;                    // M1108 S1 T<tag> of the run in progress (1..65535)
    std::uint64_t commandsBefore = 0;         // the job's commands that ran before that run
    std::uint64_t commandsTotal = 0;          // the job's wire commands
    std::string firmware;                     // FIRMWARE_NAME of the board it ran on
    std::uint16_t previousTag = 0;            // the run before (0: none)
    std::uint64_t previousCommandsBefore = 0; // and where it started
};

struct JobResumeRead {
    std::optional<JobResumeFields> fields; // empty when errors
    std::vector<Error> errors;             // file = `source`; a syntax error with its line and column
};

// Reads a record's text: a JSON object with exactly the fields above, `sha256` equal to `expectedSha256` (the key the
// file is named by), tags and counts whole numbers in range.
JobResumeRead readJobResumeRecord(const std::string& text, const std::string& source,
                                  const std::string& expectedSha256);
// The record as the JSON text readJobResumeRecord reads.
std::string jobResumeRecordText(const JobResumeFields& fields);

} // namespace delta
