#include "facecap/capture/take_format.h"

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "facecap/capture/rig_json.h"
#include "facecap/core/error.h"
#include "facecap/core/file_io.h"
#include "facecap/core/json_file.h"

namespace facecap {
namespace {

using nlohmann::json;

const json& Field(const json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end()) throw Error(where + ": field '" + key + "' is missing");
  return *it;
}

int64_t IntField(const json& j, const char* key, const std::string& where, int64_t min_value,
                 int64_t max_value = INT64_MAX) {
  const json& v = Field(j, key, where);
  // Unsigned values above INT64_MAX would wrap to negative in get<int64_t>(): refused as well.
  if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(INT64_MAX)) ||
      v.get<int64_t>() < min_value || v.get<int64_t>() > max_value) {
    throw Error(where + ": field '" + key + "' must be an integer in [" + std::to_string(min_value) + ", " +
                std::to_string(max_value) + "] (got " + v.dump() + ")");
  }
  return v.get<int64_t>();
}

std::string StringField(const json& j, const char* key, const std::string& where) {
  const json& v = Field(j, key, where);
  if (!v.is_string()) throw Error(where + ": field '" + key + "' must be a string (got " + v.dump() + ")");
  return v.get<std::string>();
}

}  // namespace

json TakeMetadataToJson(const TakeMetadata& m) {
  json j = {{"format", "facecap-take"},
            {"version", m.version},
            {"source", {{"kind", SourceKindName(m.source_kind)}, {"description", m.source_description}}},
            {"width_px", m.width_px},
            {"height_px", m.height_px},
            {"rate_hz", m.rate_hz},
            {"start_time_utc", m.start_time_utc},
            {"frame_count", m.frame_count},
            {"dropped_frames", m.dropped_frames},
            {"complete", m.complete},
            {"error", m.error},
            {"image_format", m.image_format},
            {"extra", m.extra}};
  j["rig"] = m.rig ? RigToJson(*m.rig) : json(nullptr);
  return j;
}

TakeMetadata TakeMetadataFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": top level must be a JSON object");
  if (StringField(j, "format", where) != "facecap-take") {
    throw Error(where + ": field 'format' must be \"facecap-take\"");
  }
  TakeMetadata m;
  m.version = static_cast<int>(IntField(j, "version", where, 1, INT32_MAX));
  if (m.version > kTakeFormatVersion) {
    throw Error(where + ": field 'version' is " + std::to_string(m.version) + ", newer than this program reads (" +
                std::to_string(kTakeFormatVersion) + ")");
  }
  const json& source = Field(j, "source", where);
  if (!source.is_object()) throw Error(where + ": field 'source' must be an object");
  try {
    m.source_kind = SourceKindFromName(StringField(source, "kind", where + ": source"));
  } catch (const Error& e) {
    throw Error(where + ": field 'source.kind': " + e.what());
  }
  if (source.contains("description")) {
    m.source_description = StringField(source, "description", where + ": source");
  }
  m.width_px = static_cast<int>(IntField(j, "width_px", where, 1, 65536));
  m.height_px = static_cast<int>(IntField(j, "height_px", where, 1, 65536));
  const json& rate = Field(j, "rate_hz", where);
  if (!rate.is_number() || !(rate.get<double>() >= 0) || !std::isfinite(rate.get<double>())) {
    throw Error(where + ": field 'rate_hz' must be a non-negative number (got " + rate.dump() + ")");
  }
  m.rate_hz = rate.get<double>();
  m.start_time_utc = StringField(j, "start_time_utc", where);
  m.frame_count = IntField(j, "frame_count", where, 0);
  if (j.contains("dropped_frames")) m.dropped_frames = IntField(j, "dropped_frames", where, 0);
  if (j.contains("complete")) {
    if (!j["complete"].is_boolean()) throw Error(where + ": field 'complete' must be true or false");
    m.complete = j["complete"].get<bool>();
  }
  if (j.contains("error") && !j["error"].is_null()) m.error = StringField(j, "error", where);
  if (j.contains("image_format")) {
    m.image_format = StringField(j, "image_format", where);
    if (m.image_format != "png" && m.image_format != "bmp")
      throw Error(where + ": field 'image_format' must be \"png\" or \"bmp\"");
  }
  if (j.contains("rig") && !j["rig"].is_null()) m.rig = RigFromJson(j["rig"], where + ": field 'rig'");
  if (j.contains("extra")) m.extra = j["extra"];
  return m;
}

std::string TakeMetadataPath(const std::string& dir) { return dir + "/take.json"; }
std::string TakeTimestampsPath(const std::string& dir) { return dir + "/timestamps.csv"; }

std::string TakeImagePath(const std::string& dir, bool left, int64_t index, const std::string& image_format) {
  char name[40];
  std::snprintf(name, sizeof name, "%06" PRId64 ".%s", index, image_format == "bmp" ? "bmp" : "png");
  return dir + (left ? "/left/" : "/right/") + name;
}

std::string TakeTruthPath(const std::string& dir, int64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "%06" PRId64 ".json", index);
  return dir + "/truth/" + name;
}

TakeMetadata ReadTakeMetadata(const std::string& dir) {
  const std::string path = TakeMetadataPath(dir);
  if (!std::filesystem::exists(path)) throw Error(path + ": no take metadata (not a take folder?)");
  return TakeMetadataFromJson(ReadJsonFile(path, "take metadata"), path);
}

void WriteTakeMetadata(const std::string& dir, const TakeMetadata& m, bool sync) {
  WriteFileAtomically(TakeMetadataPath(dir), TakeMetadataToJson(m).dump(2) + "\n", sync);
}

std::string FormatTakeTimestamp(const TakeTimestamp& t) {
  char line[128];
  std::snprintf(line, sizeof line, "%" PRId64 ",%" PRId64 ",%.9f,%.9f\n", t.take_index, t.source_index, t.left_time_s,
                t.right_time_s);
  return line;
}

std::vector<TakeTimestamp> ReadTakeTimestamps(const std::string& dir) {
  const std::string path = TakeTimestampsPath(dir);
  std::vector<TakeTimestamp> out;
  if (!std::filesystem::exists(path)) return out;
  const std::string text = ReadFileText(path);
  size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // partial last line from a crash: ignored
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (line_no == 1 && line.rfind("take_index", 0) == 0) continue;  // header
    TakeTimestamp t;
    char tail = 0;
    if (std::sscanf(line.c_str(), "%" SCNd64 ",%" SCNd64 ",%lf,%lf%c", &t.take_index, &t.source_index, &t.left_time_s,
                    &t.right_time_s, &tail) != 4) {
      throw Error(path + ": line " + std::to_string(line_no) + " is malformed: '" + line + "'");
    }
    if (t.take_index != static_cast<int64_t>(out.size())) {
      throw Error(path + ": line " + std::to_string(line_no) + " has take_index " + std::to_string(t.take_index) +
                  ", expected " + std::to_string(out.size()));
    }
    out.push_back(t);
  }
  return out;
}

std::string NowIso8601Utc() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const int ms =
      static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return buf;
}

}  // namespace facecap
