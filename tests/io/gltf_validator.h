// Khronos' glTF validator (npm gltf-validator) for tests: installed once into the build's scratch
// folder with npm, run with node on a .glb; its report's error and warning counts and messages.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace facecap::testing {

struct ValidatorReport {
  int errors = -1, warnings = -1;
  std::string messages;  // code and pointer of every issue, one a line
};

inline bool HaveNpm() {
  return std::system("command -v npm > /dev/null 2>&1") == 0 && std::system("command -v node > /dev/null 2>&1") == 0;
}

// The folder holding node_modules/gltf-validator (installed on first use); empty on failure.
inline std::string GltfValidatorDir(std::string* log) {
  const std::filesystem::path dir = std::filesystem::path(FACECAP_TEST_TMP) / "gltf_validator";
  if (!std::filesystem::exists(dir / "node_modules/gltf-validator/package.json")) {
    std::filesystem::create_directories(dir);
    const std::string cmd = "npm install --silent --no-audit --no-fund --prefix '" + dir.string() +
                            "' gltf-validator > '" + (dir / "npm.log").string() + "' 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      std::ifstream in(dir / "npm.log");
      std::stringstream s;
      s << in.rdbuf();
      *log = s.str();
      return "";
    }
  }
  std::ofstream(dir / "validate.js")
      << "const v = require('gltf-validator'); const fs = require('fs');\n"
         "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])), {maxIssues: 1000})\n"
         "  .then(r => { console.log(JSON.stringify(r.issues)); })\n"
         "  .catch(e => { console.error(e); process.exit(2); });\n";
  return dir.string();
}

inline ValidatorReport ValidateGlb(const std::string& validator_dir, const std::string& glb) {
  ValidatorReport r;
  const std::string out = glb + ".validator.json";
  const std::string cmd = "cd '" + validator_dir + "' && node validate.js '" + glb + "' > '" + out + "' 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    std::ifstream in(out);
    std::stringstream s;
    s << in.rdbuf();
    r.messages = "the validator failed: " + s.str();
    return r;
  }
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  r.errors = j["numErrors"].get<int>();
  r.warnings = j["numWarnings"].get<int>();
  for (const auto& m : j["messages"])
    r.messages += "severity " + std::to_string(m.value("severity", -1)) + " " + m.value("code", "") + " at " +
                  m.value("pointer", "") + ": " + m.value("message", "") + "\n";
  return r;
}

}  // namespace facecap::testing
