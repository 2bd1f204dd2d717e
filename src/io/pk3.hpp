// Internal: reading entries of .pk3 (ZIP) archives through libzip, with bounded sizes.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct zip;  // libzip's handle, kept out of this header

namespace gimbal::detail {

// Entries larger than this are refused: a stated size is not trusted for an allocation.
inline constexpr uint64_t kMaxArchiveEntryBytes = 512ull << 20;

class Pk3 {
 public:
  // Throws LoadError if `path` cannot be opened or is not a ZIP archive.
  explicit Pk3(const std::string& path);
  ~Pk3();
  Pk3(const Pk3&) = delete;
  Pk3& operator=(const Pk3&) = delete;

  const std::string& Path() const { return path_; }
  // The entry's bytes, or nullopt when there is no such entry (case-insensitive name).
  // Throws LoadError when the entry is too large or cannot be read in full.
  std::optional<std::vector<uint8_t>> Read(const std::string& entry) const;

 private:
  std::string path_;
  ::zip* zip_ = nullptr;
};

}  // namespace gimbal::detail
