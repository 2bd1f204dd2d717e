// Internal: reading entries of .pk3 (ZIP) archives through libzip, with bounded sizes.
//
// No size stated by an archive is trusted for an allocation. An entry is refused before it is
// read when its compressed size exceeds the archive, its stated size exceeds
// kMaxArchiveEntryBytes, or the two disagree with its method: a stored entry must state exactly
// its compressed size, a deflated one at most kMaxDeflateRatio times it (pk3 files use no other
// method). The read buffer starts at 8 times the compressed size and grows only with
// the data actually decoded, so a lying size costs at most a few times the bytes behind it; an
// entry that ends early, runs past its stated size or fails its CRC is a LoadError. Archives are
// opened with libzip's consistency check (every local header must agree with the central
// directory), which reads each entry's local header once at open (about 7 us an entry).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct zip;  // libzip's handle, kept out of this header

namespace gimbal::detail {

// Entries larger than this are refused, whatever the archive.
inline constexpr uint64_t kMaxArchiveEntryBytes = 512ull << 20;
// Deflate's largest expansion: at least 2 bits for a match of at most 258 bytes.
inline constexpr uint64_t kMaxDeflateRatio = 1032;

class Pk3 {
 public:
  // Throws LoadError if `path` cannot be opened, is not a ZIP archive or is inconsistent.
  explicit Pk3(const std::string& path);
  ~Pk3();
  Pk3(const Pk3&) = delete;
  Pk3& operator=(const Pk3&) = delete;

  const std::string& Path() const { return path_; }
  // The entry's bytes, or nullopt when there is no such entry (case-insensitive name).
  // Throws LoadError, for file "ARCHIVE:ENTRY", when the entry's sizes are refused (see above)
  // or its data cannot be read in full and intact.
  std::optional<std::vector<uint8_t>> Read(const std::string& entry) const;
  // The names of its entries, in the archive's order.
  std::vector<std::string> Entries() const;

 private:
  std::string path_;
  uint64_t archiveBytes_ = 0;
  ::zip* zip_ = nullptr;
};

}  // namespace gimbal::detail
