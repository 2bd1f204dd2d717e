#include "pk3.hpp"

#include <zip.h>

#include "gimbal/core/error.hpp"

namespace gimbal::detail {

Pk3::Pk3(const std::string& path) : path_(path) {
  int error = 0;
  zip_ = zip_open(path.c_str(), ZIP_RDONLY, &error);
  if (zip_ == nullptr) {
    zip_error_t ze;
    zip_error_init_with_code(&ze, error);
    const std::string why = zip_error_strerror(&ze);
    zip_error_fini(&ze);
    if (error == ZIP_ER_NOZIP || error == ZIP_ER_INCONS)
      throw LoadError(path, "not a ZIP archive (" + why + ")");
    throw LoadError(path, "cannot open archive (" + why + ")");
  }
}

Pk3::~Pk3() {
  if (zip_ != nullptr) zip_discard(zip_);
}

std::optional<std::vector<uint8_t>> Pk3::Read(const std::string& entry) const {
  const zip_int64_t index = zip_name_locate(zip_, entry.c_str(), ZIP_FL_NOCASE);
  if (index < 0) return std::nullopt;
  const std::string where = path_ + ":" + entry;
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(zip_, static_cast<zip_uint64_t>(index), 0, &st) != 0 ||
      (st.valid & ZIP_STAT_SIZE) == 0)
    throw LoadError(where, "cannot read the entry's size");
  if (st.size > kMaxArchiveEntryBytes)
    throw LoadError(where, "entry of " + std::to_string(st.size) + " bytes is too large");
  zip_file_t* file = zip_fopen_index(zip_, static_cast<zip_uint64_t>(index), 0);
  if (file == nullptr)
    throw LoadError(where, "cannot open entry (" + std::string(zip_strerror(zip_)) + ")");
  std::vector<uint8_t> bytes(static_cast<size_t>(st.size));
  zip_int64_t got = 0;
  while (static_cast<zip_uint64_t>(got) < st.size) {
    const zip_int64_t n =
        zip_fread(file, bytes.data() + got, st.size - static_cast<zip_uint64_t>(got));
    if (n <= 0) break;
    got += n;
  }
  // A stated size that lies shows as a short read (or a CRC error from libzip).
  const bool ok = static_cast<zip_uint64_t>(got) == st.size;
  zip_fclose(file);
  if (!ok)
    throw LoadError::AtOffset(
        where, "entry is shorter than its stated size of " + std::to_string(st.size) + " bytes",
        static_cast<uint64_t>(got));
  return bytes;
}

}  // namespace gimbal::detail
