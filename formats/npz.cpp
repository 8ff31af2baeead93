#include "formats/npz.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "files/atomic_file.h"
#include "files/input_file.h"

namespace geo {

int64_t NpyArray::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

Eigen::MatrixXd NpyArray::matrix() const {
  const Eigen::Index rows = shape.empty() ? 1 : shape[0];
  const Eigen::Index cols = rows == 0 ? 0 : static_cast<Eigen::Index>(numbers.size()) / rows;
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) M(r, c) = numbers[r * cols + c];
  return M;
}

namespace {

uint16_t u16(const std::string& b, size_t p) {
  return static_cast<uint16_t>(static_cast<unsigned char>(b[p]) | (static_cast<unsigned char>(b[p + 1]) << 8));
}
uint32_t u32(const std::string& b, size_t p) { return u16(b, p) | (static_cast<uint32_t>(u16(b, p + 2)) << 16); }
uint64_t u64(const std::string& b, size_t p) { return u32(b, p) | (static_cast<uint64_t>(u32(b, p + 4)) << 32); }

void put16(std::string& b, uint16_t v) {
  b += static_cast<char>(v & 0xff);
  b += static_cast<char>(v >> 8);
}
void put32(std::string& b, uint32_t v) {
  put16(b, v & 0xffff);
  put16(b, v >> 16);
}

// Value of key in the header dict text, e.g. 'descr': '<f4' -> <f4 ; 'shape': (22, 3) -> 22, 3
bool header_value(const std::string& h, const std::string& key, std::string& out) {
  const size_t k = h.find("'" + key + "'");
  if (k == std::string::npos) return false;
  size_t p = h.find(':', k);
  if (p == std::string::npos) return false;
  ++p;
  while (p < h.size() && h[p] == ' ') ++p;
  if (p >= h.size()) return false;
  if (h[p] == '\'' || h[p] == '"') {
    const size_t e = h.find(h[p], p + 1);
    if (e == std::string::npos) return false;
    out = h.substr(p + 1, e - p - 1);
  } else if (h[p] == '(') {
    const size_t e = h.find(')', p);
    if (e == std::string::npos) return false;
    out = h.substr(p + 1, e - p - 1);
  } else {
    size_t e = p;
    while (e < h.size() && h[e] != ',' && h[e] != '}') ++e;
    out = h.substr(p, e - p);
    while (!out.empty() && out.back() == ' ') out.pop_back();
  }
  return true;
}

void append_utf8(std::string& s, uint32_t c) {
  if (c < 0x80) {
    s += static_cast<char>(c);
  } else if (c < 0x800) {
    s += static_cast<char>(0xC0 | (c >> 6));
    s += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    s += static_cast<char>(0xE0 | (c >> 12));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    s += static_cast<char>(0xF0 | (c >> 18));
    s += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    s += static_cast<char>(0x80 | (c & 0x3F));
  }
}

// [offset, offset + length) lies within a buffer of `size` bytes. Written so that it cannot
// overflow: a huge offset or length read from a corrupt file must not wrap around to a small sum.
bool fits(uint64_t offset, uint64_t length, uint64_t size) { return offset <= size && length <= size - offset; }

}  // namespace

std::string parse_npy(const std::string& b, const std::string& name, NpyArray& out) {
  out = NpyArray{};
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) return name + ": not a .npy array (bad magic)";
  const int major = static_cast<unsigned char>(b[6]);
  size_t hlen, hstart;
  if (major == 1) {
    hlen = u16(b, 8);
    hstart = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) return name + ": truncated .npy header";
    hlen = u32(b, 8);
    hstart = 12;
  } else {
    return name + ": unsupported .npy version " + std::to_string(major);
  }
  if (!fits(hstart, hlen, b.size())) return name + ": truncated .npy header";
  const std::string h = b.substr(hstart, hlen);
  std::string descr, fortran, shape;
  if (!header_value(h, "descr", descr) || !header_value(h, "fortran_order", fortran) ||
      !header_value(h, "shape", shape))
    return name + ": .npy header lacks descr, fortran_order or shape: " + h;
  if (descr.size() >= 2 && descr[1] == 'O') return name + ": object arrays (pickled) are not supported";
  if (descr.size() < 3) return name + ": unsupported dtype '" + descr + "'";
  out.dtype = descr;
  {
    std::string s = shape;
    for (char& c : s)
      if (c == ',') c = ' ';
    std::istringstream ss(s);
    long long d;
    while (ss >> d) {
      if (d < 0) return name + ": negative dimension in shape (" + shape + ")";
      int64_t prod = 1;
      for (int64_t e : out.shape) prod *= e;
      if (d > 0 && prod > (int64_t{1} << 40) / d) return name + ": shape (" + shape + ") is implausibly large";
      out.shape.push_back(d);
    }
  }
  const char endian = descr[0];
  const char kind = descr[1];
  long width = 0;
  try {
    width = std::stol(descr.substr(2));
  } catch (...) {
    return name + ": unsupported dtype '" + descr + "'";
  }
  if (kind == 'O') return name + ": object arrays (pickled) are not supported";
  const bool big = endian == '>';
  const int64_t n = out.size();
  const size_t data = hstart + hlen;
  size_t item = static_cast<size_t>(width);
  if (kind == 'U') item = 4 * static_cast<size_t>(width);
  if (n > 0 && item > 0 && (b.size() - data) / item < static_cast<size_t>(n))
    return name + ": data holds " + std::to_string((b.size() - data) / std::max<size_t>(item, 1)) +
           " elements, shape (" + shape + ") needs " + std::to_string(n);
  auto raw = [&](size_t off, size_t w) {
    uint64_t v = 0;
    for (size_t i = 0; i < w; ++i) {
      const uint64_t byte = static_cast<unsigned char>(b[off + (big ? i : w - 1 - i)]);
      v = (v << 8) | byte;
    }
    return v;
  };
  if (kind == 'U' || kind == 'S') {
    out.strings.resize(n);
    for (int64_t i = 0; i < n; ++i) {
      std::string s;
      const size_t base = data + i * item;
      for (long c = 0; c < width; ++c) {
        const uint32_t ch = kind == 'U' ? static_cast<uint32_t>(raw(base + 4 * c, 4))
                                        : static_cast<unsigned char>(b[base + c]);
        if (ch == 0) break;
        append_utf8(s, ch);
      }
      out.strings[i] = s;
    }
  } else {
    out.numbers.resize(n);
    for (int64_t i = 0; i < n; ++i) {
      const size_t off = data + i * item;
      double v;
      if (kind == 'f' && width == 4) {
        const uint32_t r = static_cast<uint32_t>(raw(off, 4));
        float f;
        std::memcpy(&f, &r, 4);
        v = f;
      } else if (kind == 'f' && width == 8) {
        const uint64_t r = raw(off, 8);
        std::memcpy(&v, &r, 8);
      } else if (kind == 'i' && (width == 1 || width == 2 || width == 4 || width == 8)) {
        const uint64_t r = raw(off, width);
        const int sh = 64 - 8 * static_cast<int>(width);
        v = static_cast<double>(static_cast<int64_t>(r << sh) >> sh);
      } else if ((kind == 'u' || kind == 'b') && (width == 1 || width == 2 || width == 4 || width == 8)) {
        v = static_cast<double>(raw(off, width));
      } else {
        return name + ": unsupported dtype '" + descr + "'";
      }
      out.numbers[i] = v;
    }
  }
  if (fortran.find("True") != std::string::npos && out.shape.size() >= 2) {
    // Reorder column-major to row-major (any rank).
    const size_t rank = out.shape.size();
    auto reorder = [&](auto& vec) {
      auto src = vec;
      std::vector<int64_t> idx(rank, 0);
      for (int64_t f = 0; f < n; ++f) {
        // idx is the multi-index of Fortran position f
        int64_t c = 0;
        for (size_t d = 0; d < rank; ++d) c = c * out.shape[d] + idx[d];
        vec[c] = src[f];
        for (size_t d = 0; d < rank; ++d) {
          if (++idx[d] < out.shape[d]) break;
          idx[d] = 0;
        }
      }
    };
    if (out.is_string()) reorder(out.strings);
    else reorder(out.numbers);
  }
  return {};
}

NpzReadResult read_npz_bytes(const std::string& b, const std::string& name) {
  NpzReadResult res;
  // End of central directory: its fixed kEocdSize bytes + a comment of up to 64 KiB, at the end.
  constexpr size_t kEocdSize = 22;
  if (b.size() < kEocdSize) {
    res.error = name + ": too short to be a zip/npz file (" + std::to_string(b.size()) + " bytes)";
    return res;
  }
  size_t eocd = std::string::npos;
  const size_t lo = b.size() > kEocdSize + 65535 ? b.size() - kEocdSize - 65535 : 0;
  for (size_t p = b.size() - kEocdSize + 1; p-- > lo;)
    if (u32(b, p) == 0x06054b50) {
      eocd = p;
      break;
    }
  if (eocd == std::string::npos) {
    res.error = name + ": not a zip/npz file (no end-of-central-directory record; truncated?)";
    return res;
  }
  uint64_t entries = u16(b, eocd + 10);
  uint64_t cd_size = u32(b, eocd + 12);
  uint64_t cd_off = u32(b, eocd + 16);
  if ((cd_off == 0xffffffffu || entries == 0xffff) && eocd >= 20 && u32(b, eocd - 20) == 0x07064b50) {
    const uint64_t z64 = u64(b, eocd - 20 + 8);
    if (fits(z64, 56, b.size()) && u32(b, z64) == 0x06064b50) {
      entries = u64(b, z64 + 32);
      cd_size = u64(b, z64 + 40);
      cd_off = u64(b, z64 + 48);
    }
  }
  if (!fits(cd_off, cd_size, b.size())) {
    res.error = name + ": central directory points past the end of the file (truncated?)";
    return res;
  }
  size_t p = cd_off;
  for (uint64_t e = 0; e < entries; ++e) {
    if (!fits(p, 46, b.size()) || u32(b, p) != 0x02014b50) {
      res.error = name + ": corrupt central directory at entry " + std::to_string(e);
      return res;
    }
    const uint16_t flags = u16(b, p + 8);
    const uint16_t method = u16(b, p + 10);
    const uint32_t crc = u32(b, p + 16);
    uint64_t csize = u32(b, p + 20), usize = u32(b, p + 24);
    const uint16_t nlen = u16(b, p + 28), xlen = u16(b, p + 30), clen = u16(b, p + 32);
    uint64_t loff = u32(b, p + 42);
    if (!fits(p, uint64_t{46} + nlen + xlen + clen, b.size())) {
      res.error = name + ": corrupt central directory at entry " + std::to_string(e);
      return res;
    }
    const std::string entry = b.substr(p + 46, nlen);
    // zip64 extra field: the 0xffffffff fields, in order usize, csize, offset.
    const size_t extra_end = p + 46 + nlen + xlen;
    for (size_t x = p + 46 + nlen; x + 4 <= extra_end;) {
      const uint16_t id = u16(b, x), len = u16(b, x + 2);
      const size_t field_end = std::min<size_t>(x + 4 + len, extra_end);  // a field cannot claim past the extras
      if (id == 0x0001) {
        size_t q = x + 4;
        if (usize == 0xffffffffu && q + 8 <= field_end) usize = u64(b, q), q += 8;
        if (csize == 0xffffffffu && q + 8 <= field_end) csize = u64(b, q), q += 8;
        if (loff == 0xffffffffu && q + 8 <= field_end) loff = u64(b, q), q += 8;
      }
      x += 4 + len;
    }
    p += 46 + nlen + xlen + clen;
    const std::string where = name + ": entry '" + entry + "'";
    if (flags & 1) {
      res.error = where + " is encrypted";
      return res;
    }
    if (!fits(loff, 30, b.size()) || u32(b, loff) != 0x04034b50) {
      res.error = where + ": bad local header offset";
      return res;
    }
    const size_t data = loff + 30 + u16(b, loff + 26) + u16(b, loff + 28);
    if (!fits(data, csize, b.size())) {
      res.error = where + ": data runs past the end of the file (truncated)";
      return res;
    }
    // Sizes from the directory are checked before anything is allocated: deflate expands at most
    // about 1032:1.
    if ((method == 0 && usize != csize) || (method == 8 && usize > 1100 * csize + 1024) || usize > (uint64_t{1} << 34)) {
      res.error = where + ": implausible sizes in the zip directory (" + std::to_string(csize) + " stored, " +
                  std::to_string(usize) + " unpacked)";
      return res;
    }
    std::string content;
    if (method == 0) {
      content = b.substr(data, csize);
    } else if (method == 8) {
      content.resize(usize);
      z_stream zs{};
      if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) {
        res.error = where + ": zlib inflateInit failed";
        return res;
      }
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(b.data() + data));
      zs.avail_in = static_cast<uInt>(csize);
      zs.next_out = reinterpret_cast<Bytef*>(content.data());
      zs.avail_out = static_cast<uInt>(usize);
      const int rc = inflate(&zs, Z_FINISH);
      const uint64_t got = zs.total_out;
      inflateEnd(&zs);
      if (rc != Z_STREAM_END || got != usize) {
        res.error = where + ": deflate data is corrupt (zlib code " + std::to_string(rc) + ")";
        return res;
      }
    } else {
      res.error = where + ": unsupported compression method " + std::to_string(method);
      return res;
    }
    if (crc32(0L, reinterpret_cast<const Bytef*>(content.data()), static_cast<uInt>(content.size())) != crc) {
      res.error = where + ": CRC mismatch (corrupt file)";
      return res;
    }
    std::string key = entry;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key = key.substr(0, key.size() - 4);
    else {
      res.warnings.push_back(where + " is not a .npy entry; skipped");
      continue;
    }
    NpyArray a;
    const std::string err = parse_npy(content, name + ": array '" + key + "'", a);
    if (!err.empty()) {
      res.error = err;
      return res;
    }
    res.arrays[key] = std::move(a);
  }
  if (res.arrays.empty()) res.error = name + ": the archive holds no .npy arrays";
  return res;
}

NpzReadResult read_npz(const std::string& path) {
  std::string bytes;
  if (std::string e = files::read_input_file(path, bytes); !e.empty()) {
    NpzReadResult r;
    r.error = e;
    return r;
  }
  return read_npz_bytes(bytes, path);
}

std::string npy_bytes(const NpyArray& a) {
  std::string dtype = "<f8";
  size_t width = 0;
  if (a.is_string()) {
    for (const auto& s : a.strings) width = std::max(width, s.size());
    width = std::max<size_t>(width, 1);
    dtype = "<U" + std::to_string(width);
  }
  std::string shape;
  for (size_t i = 0; i < a.shape.size(); ++i) shape += std::to_string(a.shape[i]) + (a.shape.size() == 1 ? "," : (i + 1 < a.shape.size() ? ", " : ""));
  std::string h = "{'descr': '" + dtype + "', 'fortran_order': False, 'shape': (" + shape + "), }";
  while ((10 + h.size() + 1) % 64 != 0) h += ' ';
  h += '\n';
  std::string b = "\x93NUMPY";
  b += '\x01';
  b += '\x00';
  put16(b, static_cast<uint16_t>(h.size()));
  b += h;
  if (a.is_string()) {
    for (const auto& s : a.strings)  // ASCII only
      for (size_t c = 0; c < width; ++c) put32(b, c < s.size() ? static_cast<unsigned char>(s[c]) : 0);
  } else {
    for (double v : a.numbers) {
      uint64_t r;
      std::memcpy(&r, &v, 8);
      put32(b, static_cast<uint32_t>(r));
      put32(b, static_cast<uint32_t>(r >> 32));
    }
  }
  return b;
}

std::string npz_bytes(const std::map<std::string, NpyArray>& arrays, bool deflate) {
  std::string out, cd;
  uint16_t count = 0;
  for (const auto& [key, a] : arrays) {
    const std::string name = key + ".npy";
    const std::string raw = npy_bytes(a);
    const uint32_t crc = crc32(0L, reinterpret_cast<const Bytef*>(raw.data()), static_cast<uInt>(raw.size()));
    std::string data = raw;
    uint16_t method = 0;
    if (deflate) {
      z_stream zs{};
      deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
      data.resize(deflateBound(&zs, static_cast<uLong>(raw.size())));
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
      zs.avail_in = static_cast<uInt>(raw.size());
      zs.next_out = reinterpret_cast<Bytef*>(data.data());
      zs.avail_out = static_cast<uInt>(data.size());
      ::deflate(&zs, Z_FINISH);
      data.resize(zs.total_out);
      deflateEnd(&zs);
      method = 8;
    }
    const uint32_t off = static_cast<uint32_t>(out.size());
    auto header = [&](std::string& h, bool central) {
      put32(h, central ? 0x02014b50 : 0x04034b50);
      if (central) put16(h, 20);
      put16(h, 20);
      put16(h, 0);
      put16(h, method);
      put16(h, 0);
      put16(h, 0x21);
      put32(h, crc);
      put32(h, static_cast<uint32_t>(data.size()));
      put32(h, static_cast<uint32_t>(raw.size()));
      put16(h, static_cast<uint16_t>(name.size()));
      put16(h, 0);
      if (central) {
        put16(h, 0);
        put16(h, 0);
        put16(h, 0);
        put32(h, 0);
        put32(h, off);
      }
      h += name;
    };
    header(out, false);
    out += data;
    header(cd, true);
    ++count;
  }
  const uint32_t cd_off = static_cast<uint32_t>(out.size());
  out += cd;
  put32(out, 0x06054b50);
  put16(out, 0);
  put16(out, 0);
  put16(out, count);
  put16(out, count);
  put32(out, static_cast<uint32_t>(cd.size()));
  put32(out, cd_off);
  put16(out, 0);
  return out;
}

std::string write_npz(const std::string& path, const std::map<std::string, NpyArray>& arrays, bool deflate) {
  return files::write_file_atomically(path, npz_bytes(arrays, deflate));
}

NpyArray npy_from_matrix(const Eigen::MatrixXd& M) {
  NpyArray a;
  a.dtype = "<f8";
  a.shape = {M.rows(), M.cols()};
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c) a.numbers.push_back(M(r, c));
  return a;
}

NpyArray npy_from_strings(const std::vector<std::string>& s) {
  NpyArray a;
  a.dtype = "<U1";
  a.shape = {static_cast<int64_t>(s.size())};
  a.strings = s;
  return a;
}

}  // namespace geo
