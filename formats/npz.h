// NumPy .npz archives: a zip of .npy arrays (stored or deflated entries, zip64 sizes), and
// the .npy format itself (versions 1 to 3, little- or big-endian numbers, C or Fortran order,
// bool/int/uint/float and fixed-width unicode or byte strings; pickled objects are refused).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace geo {

struct NpyArray {
  std::string dtype;           // as in the header, e.g. "<f4", "<U13"
  std::vector<int64_t> shape;  // empty for a scalar
  std::vector<double> numbers;       // numeric arrays, in C (row-major) order
  std::vector<std::string> strings;  // string arrays (UTF-32 decoded to UTF-8), C order
  bool is_string() const { return !dtype.empty() && (dtype[1] == 'U' || dtype[1] == 'S'); }
  int64_t size() const;
  // Numeric array as a matrix: rows = shape[0], cols = product of the rest (1-D: a column).
  Eigen::MatrixXd matrix() const;
};

struct NpzReadResult {
  std::map<std::string, NpyArray> arrays;  // keyed by entry name without ".npy"
  std::string error;
  std::vector<std::string> warnings;
  bool ok() const { return error.empty(); }
};

NpzReadResult read_npz(const std::string& path);
NpzReadResult read_npz_bytes(const std::string& bytes, const std::string& name);

// Parses one .npy file held in `bytes`; returns an error message (naming `name`) or "".
std::string parse_npy(const std::string& bytes, const std::string& name, NpyArray& out);

// Writes .npy bytes (little-endian "<f8" for numbers, "<U<n>" for strings).
std::string npy_bytes(const NpyArray& a);
// Writes an .npz; `deflate` compresses entries (zlib), else they are stored. Returns "" or an
// error naming the file.
std::string write_npz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool deflate);
std::string npz_bytes(const std::map<std::string, NpyArray>& arrays, bool deflate);

NpyArray npy_from_matrix(const Eigen::MatrixXd& M);
NpyArray npy_from_strings(const std::vector<std::string>& s);

}  // namespace geo
