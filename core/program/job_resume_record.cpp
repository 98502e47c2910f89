// The job resume record's JSON, declared in job_resume_record.h.
#include "core/program/job_resume_record.h"

#include "core/base/json_reader.h"

namespace delta {

using jsonread::Reader;
using nlohmann::json;

namespace {

// A tag: a whole number 1..65535 (0 allowed when `zeroIsNone`).
bool readTag(Reader& r, const json& o, const char* key, std::uint16_t& out, bool zeroIsNone) {
    std::uint64_t v = 0;
    if (!r.count(o, key, "", v, true))
        return false;
    if (v > 65535 || (v == 0 && !zeroIsNone)) {
        r.error(key, std::string("must be ") + (zeroIsNone ? "0" : "1") + "..65535, got " + std::to_string(v));
        return false;
    }
    out = std::uint16_t(v);
    return true;
}

} // namespace

JobResumeRead readJobResumeRecord(const std::string& text, const std::string& source,
                                  const std::string& expectedSha256) {
    Reader r(source);
    JobResumeRead out;
    const json o = r.parse(text);
    if (r.ok() && !o.is_object())
        r.error("", "the record must be a JSON object, got " + Reader::typeName(o));
    if (!r.ok()) {
        out.errors = r.errors();
        return out;
    }
    r.keys(o, "",
           {"file", "sha256", "tag", "commandsBefore", "commandsTotal", "firmware", "previousTag",
            "previousCommandsBefore"});
    JobResumeFields f;
    r.string(o, "file", "", f.file, true);
    if (r.string(o, "sha256", "", f.sha256, true) && f.sha256 != expectedSha256)
        r.error("sha256", "is '" + f.sha256 + "', expected '" + expectedSha256 + "' (the job's, the file's name)");
    readTag(r, o, "tag", f.tag, false);
    r.count(o, "commandsBefore", "", f.commandsBefore, true);
    r.count(o, "commandsTotal", "", f.commandsTotal, true);
    r.string(o, "firmware", "", f.firmware, true);
    readTag(r, o, "previousTag", f.previousTag, true);
    r.count(o, "previousCommandsBefore", "", f.previousCommandsBefore, true);
    if (r.ok())
        out.fields = std::move(f);
    out.errors = r.errors();
    return out;
}

std::string jobResumeRecordText(const JobResumeFields& f) {
    const json o{{"file", f.file},
                 {"sha256", f.sha256},
                 {"tag", f.tag},
                 {"commandsBefore", f.commandsBefore},
                 {"commandsTotal", f.commandsTotal},
                 {"firmware", f.firmware},
                 {"previousTag", f.previousTag},
                 {"previousCommandsBefore", f.previousCommandsBefore}};
    return o.dump(4) + "\n";
}

} // namespace delta
