#include "pk3.hpp"

#include <zip.h>

#include <algorithm>
#include <filesystem>
#include <memory>

#include "gimbal/core/error.hpp"

namespace gimbal::detail {
namespace {

std::string ZipErrorText(int code) {
  zip_error_t ze;
  zip_error_init_with_code(&ze, code);
  std::string why = zip_error_strerror(&ze);
  zip_error_fini(&ze);
  return why;
}

// The smallest first buffer (unless the entry is smaller).
constexpr uint64_t kFirstChunkBytes = 64 << 10;

struct FileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

}  // namespace

Pk3::Pk3(const std::string& path) : path_(path) {
  std::error_code ec;
  archiveBytes_ = std::filesystem::file_size(path, ec);
  if (ec) throw LoadError(path, "cannot open archive (" + ec.message() + ")");
  int error = 0;
  zip_ = zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &error);
  if (zip_ == nullptr) {
    const std::string why = ZipErrorText(error);
    if (error == ZIP_ER_NOZIP) throw LoadError(path, "not a ZIP archive (" + why + ")");
    // ZIP_CHECKCONS reports a local header that disagrees with the central directory so.
    if (error == ZIP_ER_INCONS)
      throw LoadError(path, "inconsistent ZIP archive: its headers disagree (" + why + ")");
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
  constexpr zip_uint64_t kNeeded = ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_COMP_METHOD;
  if (zip_stat_index(zip_, static_cast<zip_uint64_t>(index), 0, &st) != 0 ||
      (st.valid & kNeeded) != kNeeded)
    throw LoadError(where, "cannot read the entry's sizes");
  const uint64_t size = st.size, packed = st.comp_size;
  const std::string stated = std::to_string(size) + " bytes";

  // Sizes first: nothing is allocated for a size the archive cannot back.
  if (packed > archiveBytes_)
    throw LoadError(where, "compressed size of " + std::to_string(packed) +
                               " bytes exceeds the archive's " + std::to_string(archiveBytes_));
  if (size > kMaxArchiveEntryBytes)
    throw LoadError(where, "entry of " + stated + " is too large (the limit is " +
                               std::to_string(kMaxArchiveEntryBytes) + ")");
  if ((st.valid & ZIP_STAT_ENCRYPTION_METHOD) != 0 && st.encryption_method != ZIP_EM_NONE)
    throw LoadError(where, "encrypted entries are not supported");
  if (st.comp_method == ZIP_CM_STORE && packed != size)
    throw LoadError(where,
                    "stored entry states " + stated + " but holds " + std::to_string(packed));
  if (st.comp_method == ZIP_CM_DEFLATE && size > kMaxDeflateRatio * packed + 64)
    throw LoadError(where, "entry states " + stated + " from " + std::to_string(packed) +
                               " compressed, more than deflate's " +
                               std::to_string(kMaxDeflateRatio) + ":1 allows");
  if (st.comp_method != ZIP_CM_STORE && st.comp_method != ZIP_CM_DEFLATE)
    throw LoadError(where, "compression method " + std::to_string(st.comp_method) +
                               " is not supported (only stored and deflate)");

  const std::unique_ptr<zip_file_t, FileCloser> file(
      zip_fopen_index(zip_, static_cast<zip_uint64_t>(index), 0));
  if (!file) throw LoadError(where, "cannot open entry (" + std::string(zip_strerror(zip_)) + ")");
  // After `got` bytes: what libzip found wrong (nullptr: plain end of data). A truncated deflate
  // stream shows as a CRC error before the stated size; newer libzip reports a short entry as
  // inconsistent.
  auto failure = [&](uint64_t got, const char* why) {
    const std::string reason = why != nullptr ? std::string(" (") + why + ")" : std::string();
    if (got < size)
      return LoadError(
          where, "entry ends after " + std::to_string(got) + " of its stated " + stated + reason);
    const int code = zip_error_code_zip(zip_file_get_error(file.get()));
    if (code == ZIP_ER_CRC) return LoadError(where, "entry data fails its CRC check" + reason);
    if (code == ZIP_ER_INCONS)
      return LoadError(where, "entry disagrees with its stated " + stated + reason);
    return LoadError(where, "cannot read entry" + reason);
  };

  // The buffer starts at 8 times the compressed size (at least 64 KiB) and doubles only as data
  // arrives, so a stated size is never allocated on trust.
  const uint64_t first = std::max<uint64_t>(kFirstChunkBytes, 8 * packed);
  std::vector<uint8_t> bytes(static_cast<size_t>(std::min(size, first)));
  uint64_t got = 0;
  while (got < size) {
    if (got == bytes.size())
      bytes.resize(static_cast<size_t>(std::min<uint64_t>(size, 2 * bytes.size())));
    const zip_int64_t n = zip_fread(file.get(), bytes.data() + got, bytes.size() - got);
    if (n < 0) throw failure(got, zip_file_strerror(file.get()));
    if (n == 0) throw failure(got, nullptr);
    got += static_cast<uint64_t>(n);
  }
  // One more read: libzip checks the CRC on reaching the end, and more data means the stated
  // size was short.
  uint8_t extra = 0;
  const zip_int64_t n = zip_fread(file.get(), &extra, 1);
  if (n < 0) throw failure(got, zip_file_strerror(file.get()));
  if (n > 0) throw LoadError(where, "entry holds more than its stated " + stated);
  return bytes;
}

std::vector<std::string> Pk3::Entries() const {
  std::vector<std::string> names;
  const zip_int64_t n = zip_get_num_entries(zip_, 0);
  for (zip_int64_t i = 0; i < n; ++i)
    if (const char* name = zip_get_name(zip_, static_cast<zip_uint64_t>(i), 0))
      names.push_back(name);
  return names;
}

}  // namespace gimbal::detail
