#include "facecap/io/contraction_csv.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "facecap/core/error.h"

namespace facecap::io {
namespace {

std::string TmpPath(const std::string& name) {
  std::filesystem::create_directories(FACECAP_TEST_TMP);
  return std::string(FACECAP_TEST_TMP) + "/" + name;
}

ContractionCurves Sample() {
  ContractionCurves c;
  c.dof_names = {"zygomatic_major_l", "zygomatic_major_r", "jaw_rad"};
  for (int f = 0; f < 10; ++f) {
    c.times_s.push_back(f / 30.0);
    c.values.push_back({0.1 * f, 0.05 * f * f / 9.0, -0.01 * f});
  }
  return c;
}

TEST(ContractionCsv, RoundTrip) {
  const auto c = Sample();
  const std::string path = TmpPath("curves.csv");
  WriteContractionCsv(c, path);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "time_s,zygomatic_major_l,zygomatic_major_r,jaw_rad");
  const auto back = ReadContractionCsv(path);
  ASSERT_EQ(back.values.size(), 10u);
  EXPECT_EQ(back.dof_names, c.dof_names);
  for (size_t f = 0; f < 10; ++f) {
    EXPECT_NEAR(back.times_s[f], c.times_s[f], 1e-6);
    for (int d = 0; d < 3; ++d) EXPECT_NEAR(back.values[f][d], c.values[f][d], 1e-8);
  }
}

TEST(ContractionCsv, HeaderOnlyIsZeroFrames) {
  auto c = Sample();
  c.times_s.clear();
  c.values.clear();
  const std::string path = TmpPath("empty_curves.csv");
  WriteContractionCsv(c, path);
  EXPECT_TRUE(ReadContractionCsv(path).values.empty());
}

TEST(ContractionCsv, BadInputNamesTheProblem) {
  auto c = Sample();
  c.values[4].pop_back();
  EXPECT_THROW(WriteContractionCsv(c, TmpPath("x.csv")), Error);
  c = Sample();
  c.dof_names[1] = "a,b";
  EXPECT_THROW(WriteContractionCsv(c, TmpPath("x.csv")), Error);
  c = Sample();
  c.times_s[3] = c.times_s[2];
  EXPECT_THROW(WriteContractionCsv(c, TmpPath("x.csv")), Error);
  const std::string path = TmpPath("broken.csv");
  std::ofstream(path) << "time_s,a,b\n0,1,2\n0.1,1,zz\n";
  try {
    ReadContractionCsv(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.csv:3: column 'b'"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "frame,a\n";
  EXPECT_THROW(ReadContractionCsv(path), Error);
  EXPECT_THROW(ReadContractionCsv(TmpPath("nope.csv")), Error);
}

}  // namespace
}  // namespace facecap::io
