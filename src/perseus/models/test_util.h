// Helpers for the models tests: committed fixtures and NumPy .npy files.
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "perseus/util/check.h"
#include "perseus/util/testing.h"

namespace perseus::models::testing {

inline std::string Fixture(const std::string& name) {
  return perseus::testing::SourceDir() + "/src/perseus/models/testdata/" + name;
}

// Copies a fixture (a model file) into `dir`, beside a card variant written there, so edits to
// the card do not touch the fixture.
inline void CopyFixture(const std::string& name, const std::string& dir) {
  std::ifstream in(Fixture(name), std::ios::binary);
  std::ofstream(dir + "/" + name, std::ios::binary) << in.rdbuf();
}

// Reads a little-endian float32 C-order .npy file (what numpy.save writes) into an N-D CV_32F.
inline cv::Mat ReadNpy(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  PERSEUS_CHECK(f.good(), "{}: cannot open", path);
  char magic[8];
  f.read(magic, 8);
  PERSEUS_CHECK(std::string(magic + 1, 5) == "NUMPY", "{}: not an .npy file", path);
  uint32_t header_len = 0;
  if (magic[6] == 1) {
    uint16_t n = 0;
    f.read(reinterpret_cast<char*>(&n), 2);
    header_len = n;
  } else {
    f.read(reinterpret_cast<char*>(&header_len), 4);
  }
  std::string header(header_len, '\0');
  f.read(header.data(), header_len);
  PERSEUS_CHECK(header.find("'<f4'") != std::string::npos, "{}: expected float32", path);
  PERSEUS_CHECK(header.find("'fortran_order': False") != std::string::npos, "{}: C order", path);
  const size_t open = header.find('(', header.find("'shape'"));
  const size_t close = header.find(')', open);
  std::vector<int> shape;
  std::string dims = header.substr(open + 1, close - open - 1);
  size_t pos = 0;
  while (pos < dims.size()) {
    const size_t comma = dims.find(',', pos);
    const std::string tok =
        dims.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    if (tok.find_first_of("0123456789") != std::string::npos) shape.push_back(std::stoi(tok));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  cv::Mat m(static_cast<int>(shape.size()), shape.data(), CV_32F);
  f.read(reinterpret_cast<char*>(m.ptr<float>()), m.total() * sizeof(float));
  PERSEUS_CHECK(f.good(), "{}: truncated", path);
  return m;
}

// Element (n, c, y, x) of a 4-D CV_32F blob.
inline float& At4(cv::Mat& m, int n, int c, int y, int x) {
  const int idx[] = {n, c, y, x};
  return m.at<float>(idx);
}
inline float At4(const cv::Mat& m, int n, int c, int y, int x) {
  const int idx[] = {n, c, y, x};
  return m.at<float>(idx);
}

// Largest absolute difference of two N-D CV_32F arrays of the same shape.
inline double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  PERSEUS_CHECK(a.total() == b.total(), "sizes differ: {} vs {}", a.total(), b.total());
  double m = 0;
  const float* pa = a.ptr<float>();
  const float* pb = b.ptr<float>();
  for (size_t i = 0; i < a.total(); ++i) m = std::max(m, std::abs(double(pa[i]) - pb[i]));
  return m;
}

// Copies a fixture card into dir with `replace` applied (one textual substitution each), and
// the model file it names, so the copy can be broken in one field.
inline std::string WriteCardVariant(const std::string& dir, const std::string& fixture_card,
                                    const std::vector<std::pair<std::string, std::string>>& edits,
                                    const std::string& out_name = "card.yaml") {
  std::ifstream in(Fixture(fixture_card));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] : edits) {
    const size_t at = text.find(from);
    PERSEUS_CHECK(at != std::string::npos, "'{}' not in {}", from, fixture_card);
    text.replace(at, from.size(), to);
  }
  const std::string path = dir + "/" + out_name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace perseus::models::testing
