#include "facecap/core/json_file.h"

#include <gtest/gtest.h>

#include <functional>

#include "../test_util.h"
#include "facecap/core/error.h"

namespace facecap {
namespace {

using testing::ScratchDir;
using testing::WriteText;

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(JsonFile, ReadsAnObject) {
  const std::string path = ScratchDir("json_file_read") + "/a.json";
  WriteText(path, R"({"name": "rig", "values": [1, 2.5]})");
  const nlohmann::json j = ReadJsonFile(path, "muscle rig");
  EXPECT_EQ(j["name"], "rig");
  EXPECT_DOUBLE_EQ(j["values"][1].get<double>(), 2.5);
}

TEST(JsonFile, EmptyObjectAndArrayAreValid) {
  EXPECT_TRUE(ParseJsonText("{}", "x").empty());
  EXPECT_TRUE(ParseJsonText("[]", "x").is_array());
}

TEST(JsonFile, MissingFileNamesTheFileWhatAndWhy) {
  const std::string m = MessageOf([] { ReadJsonFile("/nonexistent/rig.json", "muscle rig"); });
  EXPECT_NE(m.find("/nonexistent/rig.json: cannot open the muscle rig"), std::string::npos) << m;
  EXPECT_NE(m.find("No such file"), std::string::npos) << m;
}

TEST(JsonFile, TruncatedFileNamesTheByte) {
  const std::string path = ScratchDir("json_file_cut") + "/cut.json";
  WriteText(path, R"({"markers": [1, 2)");
  const std::string m = MessageOf([&] { ReadJsonFile(path, "marker layout"); });
  EXPECT_NE(m.find(path + ": not valid JSON at byte 18"), std::string::npos) << m;
}

TEST(JsonFile, GarbageTextIsRejected) {
  const std::string m = MessageOf([] { ParseJsonText("not json", "setup.json"); });
  EXPECT_NE(m.find("setup.json: not valid JSON at byte 2"), std::string::npos) << m;
}

TEST(JsonFile, DirectoryIsNotAJsonFile) {
  EXPECT_THROW(ReadJsonFile(ScratchDir("json_file_dir"), "setup file"), Error);
}

}  // namespace
}  // namespace facecap
