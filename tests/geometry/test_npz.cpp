#include "formats/npz.h"

#include "test_util.h"

#include <fstream>

using namespace geo;

namespace {
std::map<std::string, NpyArray> sample() {
  std::map<std::string, NpyArray> m;
  Eigen::MatrixXd A(3, 2);
  A << 1, 2, 3, 4.5, -6, 1e-300;
  m["a"] = npy_from_matrix(A);
  m["names"] = npy_from_strings({"Hips", "LeftHand", ""});
  Eigen::MatrixXd big = Eigen::MatrixXd::Random(500, 22);
  m["big"] = npy_from_matrix(big);
  return m;
}
}  // namespace

TEST_CASE("npz round trip, stored and deflated entries") {
  for (bool deflate : {false, true}) {
    const auto m = sample();
    const std::string bytes = npz_bytes(m, deflate);
    const NpzReadResult r = read_npz_bytes(bytes, "mem.npz");
    REQUIRE_MESSAGE(r.ok(), r.error);
    REQUIRE(r.arrays.size() == 3);
    CHECK((r.arrays.at("a").matrix() - m.at("a").matrix()).norm() == 0.0);
    CHECK((r.arrays.at("big").matrix() - m.at("big").matrix()).norm() == 0.0);
    CHECK(r.arrays.at("names").strings == m.at("names").strings);
    CHECK(r.arrays.at("a").shape == std::vector<int64_t>{3, 2});
  }
  // Deflate actually compresses the zero-heavy payload.
  std::map<std::string, NpyArray> z;
  z["zeros"] = npy_from_matrix(Eigen::MatrixXd::Zero(1000, 10));
  CHECK(npz_bytes(z, true).size() < npz_bytes(z, false).size() / 10);
  const std::string path = geo_test::tmp_path("t.npz");
  REQUIRE(write_npz(path, sample(), true).empty());
  CHECK(read_npz(path).ok());
}

namespace {
std::string npy_raw(const std::string& header, const std::string& data) {
  std::string h = header;
  while ((10 + h.size() + 1) % 16) h += ' ';
  h += '\n';
  std::string b = "\x93NUMPY\x01";
  b += '\0';
  b += static_cast<char>(h.size() & 0xff);
  b += static_cast<char>(h.size() >> 8);
  return b + h + data;
}
}  // namespace

TEST_CASE("npy dtypes: float32, int64, big-endian int32, unicode, Fortran order, scalar") {
  NpyArray a;
  {
    float f[2] = {1.5f, -2.25f};
    REQUIRE(parse_npy(npy_raw("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }",
                              std::string(reinterpret_cast<char*>(f), 8)),
                      "f4", a)
                .empty());
    CHECK(a.numbers == std::vector<double>{1.5, -2.25});
  }
  {
    int64_t v[3] = {-5, 7, 1ll << 40};
    REQUIRE(parse_npy(npy_raw("{'descr': '<i8', 'fortran_order': False, 'shape': (3,), }",
                              std::string(reinterpret_cast<char*>(v), 24)),
                      "i8", a)
                .empty());
    CHECK(a.numbers == std::vector<double>{-5, 7, static_cast<double>(1ll << 40)});
  }
  {
    const std::string be("\xff\xff\xff\xfe\x00\x00\x01\x00", 8);
    REQUIRE(parse_npy(npy_raw("{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }", be), "be", a).empty());
    CHECK(a.numbers == std::vector<double>{-2, 256});
  }
  {
    // 2x3 Fortran order: memory holds columns.
    double v[6] = {1, 4, 2, 5, 3, 6};
    REQUIRE(parse_npy(npy_raw("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }",
                              std::string(reinterpret_cast<char*>(v), 48)),
                      "fo", a)
                .empty());
    Eigen::MatrixXd M(2, 3);
    M << 1, 2, 3, 4, 5, 6;
    CHECK((a.matrix() - M).norm() == 0.0);
  }
  {
    std::string u;
    for (char ch : std::string("Hi\0\0ab\0\0", 8)) u += std::string(1, ch) + std::string(3, '\0');
    REQUIRE(parse_npy(npy_raw("{'descr': '<U4', 'fortran_order': False, 'shape': (2,), }", u), "u", a).empty());
    CHECK(a.strings == std::vector<std::string>{"Hi", "ab"});
  }
  {
    REQUIRE(parse_npy(npy_raw("{'descr': '<U3', 'fortran_order': False, 'shape': (), }", std::string("m\0\0\0a\0\0\0n\0\0\0", 12)),
                      "scalar", a)
                .empty());
    CHECK(a.strings == std::vector<std::string>{"man"});
  }
  CHECK(parse_npy(npy_raw("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }", "xxxxxxxxxxxxxxxx"), "obj.npy", a)
            .find("pickled") != std::string::npos);
  CHECK(parse_npy(npy_raw("{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }", "12345678"), "short.npy", a)
            .find("needs 4") != std::string::npos);
  CHECK(parse_npy("garbage!garbage!", "bad.npy", a).find("bad magic") != std::string::npos);
  CHECK(parse_npy(npy_raw("{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", std::string(16, '\0')), "c.npy", a)
            .find("unsupported dtype") != std::string::npos);
}

TEST_CASE("npz bad input: not a zip, truncated, corrupt entry, missing file, empty archive") {
  const std::string good = npz_bytes(sample(), true);
  auto err = [](const std::string& bytes) { return read_npz_bytes(bytes, "x.npz").error; };
  CHECK(err("hello").find("too short") != std::string::npos);
  CHECK(err(std::string(100, 'z')).find("end-of-central-directory") != std::string::npos);
  CHECK(err(good.substr(0, good.size() / 2)).find("x.npz") != std::string::npos);
  std::string corrupt = good;
  corrupt[60] ^= 0x55;  // inside the first entry's deflate data
  const std::string e = err(corrupt);
  CHECK_MESSAGE(e.find("entry '") != std::string::npos, e);
  CHECK(err(npz_bytes({}, false)).find("no .npy arrays") != std::string::npos);
  CHECK(read_npz("/nonexistent/x.npz").error.find("cannot open") != std::string::npos);
}

TEST_CASE("npz bad input: offsets so large that offset + length wraps around (found by libFuzzer)") {
  // 56 bytes: an end-of-central-directory record asking for zip64, whose locator points the
  // zip64 record at offset 0xffff...f8fc5f: `z64 + 56 <= size` wrapped around to true and the
  // reader read far past the buffer.
  const std::string hex =
      "00000000d22e504b06074d5ffff8fcffffffffffffff00002c79504b0506ffffff84ffffffff69ffe1c5c5c5c5c500ffe1c5c5c5c5c5c500";
  std::string bytes;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) bytes += char(std::stoi(hex.substr(i, 2), nullptr, 16));
  REQUIRE(bytes.size() == 56);
  const NpzReadResult r = read_npz_bytes(bytes, "wrap.npz");
  CHECK(!r.ok());
  CHECK(r.error.find("wrap.npz") != std::string::npos);
}

TEST_CASE("npz as numpy writes it: deflated entries with zip64 local headers (tiny asset)") {
  // tests/geometry/data/numpy_style.npz: written with Python's zipfile exactly as
  // numpy.savez_compressed does (ZIP_DEFLATED, force_zip64=True: sizes 0xffffffff in the local
  // headers, the real ones in a zip64 extra field and in the central directory).
  const NpzReadResult r = read_npz(std::string(MESHRET_TEST_ASSETS) + "/numpy_style.npz");
  REQUIRE_MESSAGE(r.ok(), r.error);
  REQUIRE(r.arrays.size() == 3);
  Eigen::MatrixXd A(2, 3);
  A << 1.5, -2, 3, 4, 5, 6.25;
  CHECK((r.arrays.at("a").matrix() - A).norm() == 0.0);
  CHECK(r.arrays.at("a").dtype == "<f4");
  CHECK(r.arrays.at("names").strings == std::vector<std::string>{"Hips", "Spine"});
  CHECK(r.arrays.at("k").shape.empty());
  CHECK(r.arrays.at("k").numbers == std::vector<double>{-7});
}
